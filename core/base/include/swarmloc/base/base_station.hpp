// The base station: collects every unit's measurements (sequence
// accounting: a duplicate or a stale epoch is dropped, a gap counted), keeps a sliding window,
// runs the estimator plugin named in base.yaml at a set rate, publishes every unit's pose and
// covariance back, and publishes the LiDAR schedule so no two facing units fire at once
// (§5.3.1: two LIDAR-Lites aimed at each other corrupt each other's readings).
//
// base.yaml is read by config.hpp (keys: docs/runtime.md "base.yaml").
#pragma once

#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "swarmloc/base/assignment.hpp"
#include "swarmloc/base/config.hpp"
#include "swarmloc/estimation/problem.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/log/log.hpp"
#include "swarmloc/plugin_host/config.hpp"
#include "swarmloc/plugin_host/plugin.hpp"
#include "swarmloc/timesync/time_server.hpp"
#include "swarmloc/transport/epoch.hpp"
#include "swarmloc/transport/mqtt.hpp"
#include "swarmloc/transport/sequence.hpp"
#include "swarmloc/transport/transport.hpp"

namespace swarmloc::base {

// Greedy colouring of the "may face each other" graph (A targets B and B targets A): units of
// one group may fire together, groups take turns. Deterministic (config order).
std::vector<std::vector<std::string>> lidar_groups(const std::vector<BaseUnit>& units);

// A node as the pointing hint sees it: the newest estimate, and how old it is.
struct HintNode {
  double x_mm = 0, y_mm = 0, phi_rad = 0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // over (x, y, phi); only 2x2 used for a target
  bool has_heading = false;
  double age_s = 0;  // since the estimate was made (0: a known unit)
};

// A hint wider than this is left out: its ±3σ region is the whole circle anyway.
inline constexpr double kMaxHintSigmaRad = 1.0;

// Where `unit` should see `target`, in its body frame (as a Measurement's theta):
// bearing = atan2(target - unit) - phi_unit, wrapped to [-pi, pi); σ to first order from both
// position covariances across the line of sight / distance, the unit's heading variance and
// cross terms, plus max_speed·age of motion of either end across the line of sight; floored
// at one encoder step. nullopt without the unit's heading, at zero distance, or σ >
// kMaxHintSigmaRad.
std::optional<transport::PointingHint> pointing_hint(const HintNode& unit, const HintNode& target,
                                                     double max_speed_mm_s);

struct BaseStats {
  std::uint64_t received = 0;
  std::uint64_t accepted = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t stale = 0;
  // Stale arrivals between those of the newer epoch: two processes with one unit id
  // (StreamStats::interleaved), summed over units.
  std::uint64_t interleaved = 0;
  std::uint64_t implausible = 0;     // a sequence jump or an epoch no sender makes: dropped
  std::uint64_t future = 0;          // stamped more than max_future_s ahead of the base's time
  std::uint64_t too_old = 0;         // stamped before the window already when it arrived
  std::uint64_t unknown_unit = 0;    // a measurement from a unit not in the config: dropped
  std::uint64_t unknown_target = 0;  // a new target id beyond max_new_landmarks: dropped
  std::uint64_t solves = 0;
  std::uint64_t solve_failures = 0;
  std::uint64_t poses_published = 0;
  std::uint64_t non_finite = 0;  // unit poses the estimator returned NaN/inf: not published
  std::uint64_t schedules_published = 0;
  std::uint64_t window_evicted = 0;  // left the window: older than window_s, or it was full
  // Evicted because the window held max_measurements: always the oldest of the unit holding
  // the most, so one unit's flood costs that unit alone. In all, and per unit id.
  std::uint64_t window_full = 0;
  std::map<std::string, std::uint64_t> window_full_by_unit;
  std::uint64_t assignments = 0;  // assignment rounds run
  std::uint64_t retargets = 0;    // units whose target list changed in a round
  std::uint64_t hints_sent = 0;  // (unit, assigned target) pairs of a schedule with a pointing hint
  std::uint64_t hints_withheld = 0;    // ... without, because:
  std::uint64_t hints_no_heading = 0;  //   the base has no full pose of the unit
  std::uint64_t hints_no_target = 0;   //   ... no position of the target
  std::uint64_t hints_too_vague = 0;   //   sigma > kMaxHintSigmaRad (or the two coincide)
};

class BaseStation {
 public:
  // `epochs` names this run (transport/epoch.hpp): the wall clock for `swarmloc base`, a
  // counted source in the simulator.
  BaseStation(BaseConfig config, plugin_host::Estimator estimator, transport::Transport& transport,
              hal::Clock& clock, log::LogSink log = log::stderr_sink(),
              transport::EpochSource epochs = transport::wall_clock_epochs());

  // `clock` is swarm time: every time the base sends or compares is on it.
  hal::Status start();  // subscribes to every unit's measurements and time requests
  // Polls the transport, publishes schedules and runs the estimator when due; returns the
  // next time something is due.
  hal::TimePoint step();
  // Runs the estimator on the window now and publishes poses.
  hal::Result<estimation::Solution> solve_now();
  // The estimator on any measurement set (the simulator's per-position estimates).
  hal::Result<estimation::Solution> solve(const std::vector<transport::Measurement>& measurements);
  // The problem the window makes (units of the config + landmarks named or seen).
  [[nodiscard]] estimation::Problem problem_of(
      const std::vector<transport::Measurement>& measurements) const;

  // The window's measurements in the order they arrived.
  [[nodiscard]] std::vector<transport::Measurement> window() const;
  [[nodiscard]] std::size_t window_size() const { return window_size_; }
  // How many of the window's measurements are `unit`'s.
  [[nodiscard]] std::size_t window_share(const std::string& unit) const;
  [[nodiscard]] const BaseStats& stats() const { return stats_; }
  // The swarm-time responder: each unit's sync state as it reported it in its newest request,
  // replies sent, requests from units not in the config.
  [[nodiscard]] const timesync::TimeServer& time_server() const { return *time_server_; }
  [[nodiscard]] std::uint64_t epoch() const { return epoch_; }
  [[nodiscard]] const transport::SequenceTracker& sequences() const { return tracker_; }
  [[nodiscard]] const std::optional<estimation::Solution>& last_solution() const { return last_; }
  [[nodiscard]] const estimation::Problem& last_problem() const { return last_problem_; }
  [[nodiscard]] const BaseConfig& config() const { return config_; }
  [[nodiscard]] std::string_view estimator_name() const { return estimator_.name(); }
  // The estimator itself (`swarmloc replay` asks it for smoothed estimates between solves).
  [[nodiscard]] plugin_host::Estimator& estimator() { return estimator_; }
  // Wall time of the newest successful estimator run (s; 0 before the first).
  [[nodiscard]] double last_solve_s() const { return last_solve_s_; }
  // The newest pose published of each unit (a unit whose estimate went non-finite keeps its
  // last finite one), by unit id: what a subscriber to the poses last received.
  [[nodiscard]] const std::map<std::string, transport::PoseEstimate>& published_poses() const {
    return last_good_;
  }
  // The slots of the schedules published last, by unit id (a unit with no slot is absent).
  [[nodiscard]] const std::map<std::string, std::vector<transport::ScheduleSlot>>&
  published_schedules() const {
    return last_schedules_;
  }
  // The window's measurements stamped at or after `t_s` (base clock), newest first per unit:
  // the recent ones without copying the whole window.
  [[nodiscard]] std::vector<transport::Measurement> window_since(double t_s) const;
  // Every accepted measurement (the simulator records them).
  void set_measurement_listener(std::function<void(const transport::Measurement&)> l) {
    listener_ = std::move(l);
  }
  void clear_window();
  // The targets each unit is told to range now (assignment enabled), by unit id.
  [[nodiscard]] const std::map<std::string, std::vector<std::string>>& assignment() const {
    return assigned_;
  }
  // Runs an assignment round now (also done every assignment.period_s by step()).
  void reassign();

 private:
  void on_measurement(const transport::Measurement& m);
  void publish_schedules(hal::TimePoint now);
  // publish_schedules()'s steps: the slots of every unit, from the assignment or the groups.
  using SlotsByUnit = std::map<std::string, std::vector<transport::ScheduleSlot>>;
  using HintCache =
      std::map<std::pair<std::string, std::string>, std::optional<transport::PointingHint>>;
  void assigned_schedules(double t, long long k0, SlotsByUnit& per_unit);
  void group_schedules(long long k0, SlotsByUnit& per_unit);
  std::optional<transport::PointingHint> cached_hint(HintCache& hints, const std::string& unit,
                                                     const std::string& target, double t);
  void publish_poses(const estimation::Problem& p, const estimation::Solution& s);
  void refuse_non_finite(const std::string& id);
  void remember_estimates(const estimation::Problem& p, const estimation::Solution& s);
  // A known unit's given pose, else the newest estimate of a unit or landmark (seen_).
  [[nodiscard]] std::optional<HintNode> hint_node(const std::string& id, double now) const;
  [[nodiscard]] double seconds(hal::TimePoint t) const;

  BaseConfig config_;
  plugin_host::Estimator estimator_;
  transport::Transport& transport_;
  hal::Clock& clock_;
  log::LogSink log_;
  transport::SequenceTracker tracker_;
  std::map<std::string, std::uint64_t> interleaved_seen_;  // per unit, as last logged
  // The window, per unit, each in arrival order; `order` numbers arrivals across units. Kept
  // per unit so that a full window evicts from the unit holding the most in O(log units), and
  // a flooding unit pushes out its own measurements, not the others'.
  struct Held {
    std::uint64_t order = 0;
    transport::Measurement m;
  };
  std::map<std::string, std::deque<Held>> window_;
  std::size_t window_size_ = 0;
  std::uint64_t next_order_ = 0;
  // Units with measurements in the window, the one to evict from first: the most held, among
  // equals the one whose oldest arrived first (so equal shares evict oldest first overall).
  struct Share {
    std::size_t held;
    std::uint64_t oldest;
    const std::string* unit;  // a key of window_
    bool operator<(const Share& o) const {
      return held != o.held ? held > o.held : oldest < o.oldest;
    }
  };
  std::set<Share> shares_;
  // Measurements in the window per target that is neither a unit nor a config landmark.
  std::map<std::string, std::size_t> new_targets_;
  std::set<std::string> known_targets_;  // units and config landmarks
  void push_window(const transport::Measurement& m);
  // Removes the oldest measurement of `unit`'s window (`q`, not empty).
  void pop_window(const std::string& unit, std::deque<Held>& q);
  void evict_for_cap();
  std::vector<std::vector<std::string>> groups_;  // whole-unit LiDAR turns; only without assignment
  std::set<std::string> unit_ids_;
  hal::TimePoint next_solve_{}, next_schedule_{};
  std::uint64_t pose_seq_ = 0, schedule_seq_ = 0, epoch_ = 0;
  std::optional<estimation::Solution> last_;
  estimation::Problem last_problem_;
  BaseStats stats_;
  std::unique_ptr<timesync::TimeServer> time_server_;
  std::function<void(const transport::Measurement&)> listener_;
  // Assignment: the newest estimate of every unit and landmark and when it was made (s), the lists
  // sent.
  struct Seen {
    geometry::PoseGaussian pose;
    bool has_heading = false;
    double t = 0;
  };
  std::map<std::string, Seen> seen_;
  std::map<std::string, transport::PoseEstimate> last_good_;  // per unit, its last finite pose
  std::map<std::string, std::vector<std::string>> assigned_;
  std::map<std::string, std::vector<transport::ScheduleSlot>> last_schedules_;
  double last_solve_s_ = 0;
  hal::TimePoint next_assignment_{};
};

}  // namespace swarmloc::base
