// Moving units and landmarks over time (thesis §5.2 tracks a moving landmark, §6.3
// asks for filtering): one extended Kalman filter over the stacked constant-velocity states of
// every tracked node, fed by timestamped range-bearing measurements, with Mahalanobis gating.
//
// A stacked filter rather than one per node: a measurement between two tracked units couples
// their errors, and dropping that cross-covariance is exactly the double counting the thesis
// scheme suffers from (§4.3). For the swarm sizes of a base station (tens of nodes) the dense
// covariance is small.
//
// State per unit: x, y [mm], vx, vy [mm/s], φ [rad], ω [rad/s]; per landmark: x, y, vx, vy.
// Known units (pose given in the problem) are not tracked; their pose and covariance enter
// each measurement they take part in.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "swarmloc/estimator_abi.h"

namespace swarmloc::tracker {

struct Options {
  // Continuous white-noise acceleration densities of the constant-velocity model.
  double accel_noise = 2500.0;         // mm²/s³ (≈ 50 mm/s² over a second)
  double heading_noise = 1e-3;         // rad²/s³
  double initial_speed_sigma = 300.0;  // mm/s: a new track's velocity prior
  double initial_turn_sigma = 0.5;     // rad/s
  // Velocity mean reversion (0 = off, pure constant velocity): the velocity decays towards
  // zero with this time constant between updates (v ← v·e^(−dt/τ)). A robot that stops and
  // turns at its waypoints is not a constant-velocity target: a starved track would coast on
  // at its old speed without bound, with τ it travels at most v·τ. With accel_noise q the
  // stationary speed spread is sqrt(q·τ/2): τ = 8 s and q = 2500 give 100 mm/s, the swarm's
  // robot speed.
  double velocity_tau_s = 0.0;
  // Mahalanobis gate on the 2-D (ρ, θ) innovation: χ²(2) at 0.999 (thesis outliers: missed
  // landmarks, 1 cm weak returns).
  double gate = 13.82;
  // After this many consecutive gated measurements of one node the track is restarted from the
  // newest one (it was initialised on an outlier, or the node jumped).
  int reinit_after = 5;
  // Bootstrap of a unit nobody has placed yet (the moving swarm). Readings that no
  // track can use yet are kept this long (s; 0 = off): two readings by an untracked unit of
  // two placed nodes place it with its heading (the two-point alignment in tracker.cpp), and
  // when a unit gets a position or a heading by other means its kept readings are replayed,
  // their noise grown by what the motion model allows over their age.
  double bootstrap_window_s = 3.0;
  // A track whose position σ (sqrt of the covariance trace) grows beyond this is dropped
  // (mm; 0 = never): the node reads unresolved, so the base has it searched for again, rather
  // than a guess metres off being reported.
  double drop_sigma_mm = 0.0;
  // Units on differential-drive robots (0 = off): the unit's frame faces the robot's way of
  // travel and sits on its axis of rotation, so it never moves sideways; it drives along φ
  // and turns on the spot. Each prediction over dt then fuses the pseudo-measurement
  // "lateral speed −vx·sin φ + vy·cos φ = 0" with variance q/dt, q this density (mm²/s): a
  // white-noise lateral speed, so how often it is applied does not change what it claims.
  // It ties the heading to the track's motion between visits, and the motion to the heading.
  double nonholonomic_noise = 0.0;
};

bool parse_options(const char* params_json, Options& options, std::string& error);

struct Stats {
  std::uint64_t fused = 0;
  std::uint64_t gated = 0;     // rejected by the Mahalanobis gate
  std::uint64_t stale = 0;     // at or before the time already fused in an earlier call
  std::uint64_t unusable = 0;  // neither end had enough state to use it (yet)
  std::uint64_t reinitialised = 0;
  std::uint64_t bootstrapped = 0;        // units placed by the two-point alignment
  std::uint64_t replayed = 0;            // kept readings fused once an end was placed
  std::uint64_t dropped = 0;             // tracks dropped past drop_sigma_mm
  std::uint64_t headings_restarted = 0;  // a heading σ past 0.5 rad: restarted from a reading
  std::uint64_t constraints = 0;         // nonholonomic pseudo-measurements fused
  std::uint64_t constraints_gated =
      0;  // ... and rejected by the gate (a heading far off the motion)
};

class Tracker {
 public:
  explicit Tracker(Options options) : options_(options) {}

  // Fuses the problem's measurements that are newer than anything fused by earlier calls, in
  // time order, then writes every node's estimate at problem.t (predicted; never earlier than
  // the newest fused measurement) into `out`. Returns false with a message naming the field on
  // bad input.
  bool solve(const swl_problem& problem, swl_solution& out, std::string& error);

  [[nodiscard]] const Stats& stats() const { return stats_; }
  [[nodiscard]] double time() const { return time_; }

 private:
  struct Track {
    std::string key;
    bool unit = false;
    bool has_heading = false;
    int offset = 0;
    int rejections = 0;
  };
  // A reading kept for the bootstrap, by node key (problem indices change between calls).
  struct Pending {
    std::string from, to;
    swl_measurement m;
  };
  int find(const std::string& key) const;
  void remove_track(int index);
  // `mean` is (x, y) or (x, y, φ), `cov` its covariance and `cross` its covariance with the
  // state so far (rows as mean, or empty).
  int add_track(const std::string& key, bool unit, const Eigen::VectorXd& mean,
                const Eigen::MatrixXd& cov, const Eigen::MatrixXd& cross);
  void predict(double t);
  // Moves (x, p) — the filter's or a copy of it — forward by dt: the motion model, and with
  // Options::nonholonomic_noise its pseudo-measurement along the way.
  void advance(double dt, Eigen::VectorXd& x, Eigen::MatrixXd& p);
  // The nonholonomic pseudo-measurement over dt on each unit track with a heading.
  void constrain_lateral_speed(double dt, Eigen::VectorXd& x, Eigen::MatrixXd& p);
  // One reading's ends as the filter sees them: known (an anchor), tracked (its track index)
  // or neither, and the measuring end's pose, covariance and state indices (-1 untracked).
  struct Ends {
    bool from_known = false, to_is_unit = false, to_known = false;
    std::string to_key;
    int from_track = -1, to_track = -1;
    Eigen::Vector3d from_pose = Eigen::Vector3d::Zero();
    Eigen::Matrix3d from_cov = Eigen::Matrix3d::Zero();
    std::array<int, 3> from_idx = {-1, -1, -1};
  };
  void process(const swl_problem& problem, const swl_measurement& m);
  [[nodiscard]] Ends ends_of(const swl_problem& problem, const swl_measurement& m) const;
  void set_from_indices(Ends& e) const;
  // Drops a unit track's heading that grew too vague to linearise about.
  void restart_if_lost(int track);
  // A new track for the measured end, placed by the reading (the measuring end has a pose).
  void initialise_target(const swl_measurement& m, const Ends& e);
  // The measuring unit's first heading, from its bearing to a positioned node.
  void fix_heading(const swl_problem& problem, const swl_measurement& m, const Ends& e);
  // The EKF update with a reading between two positioned ends, gated.
  void update_range_bearing(const swl_problem& problem, const swl_measurement& m, Ends& e);
  // True when the innovation's squared Mahalanobis distance d2 passes the gate; a reject
  // counts against the measured node's track and restarts it after Options::reinit_after.
  bool gate(const swl_problem& problem, const swl_measurement& m, Ends& e, double d2);
  void keep(const swl_problem& problem, const swl_measurement& m);
  bool two_point(const swl_problem& problem, const swl_measurement& m);
  void replay(const swl_problem& problem);
  [[nodiscard]] swl_measurement aged(const swl_measurement& m, double age) const;

  std::vector<Pending> pending_;
  std::unordered_map<std::string, std::uint32_t> index_;  // node key → index in this call's problem
  std::vector<std::string> placed_;  // units placed or given a heading since the last replay

  Options options_;
  std::vector<Track> tracks_;
  Eigen::VectorXd x_;
  Eigen::MatrixXd p_;
  double time_ = -std::numeric_limits<double>::infinity();
  double watermark_ = -std::numeric_limits<double>::infinity();
  Stats stats_;
};

}  // namespace swarmloc::tracker
