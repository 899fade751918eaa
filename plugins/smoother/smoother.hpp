// Fixed-lag smoother for the moving swarm: a sliding-window maximum-a-posteriori estimate of
// every unknown unit's states (x, y, φ, forward speed v) on a grid of times
// Options::state_interval_s apart within the last Options::window_s seconds, plus the standalone
// landmarks' positions, re-linearized at every solve (Strasdat et al., "Visual SLAM: Why filter?":
// re-linearizing a window beats filtering per unit of compute; GTSAM's BatchFixedLagSmoother is the
// model).
//
// Factors: wrapped range-bearing readings (thesis eqs. 4.35/4.49, robust loss and gate as in
// `joint`), a motion factor between a unit's consecutive states (the robot drives along its
// heading at speed v and never sideways: differential drive; heading and speed random walks),
// the known units' poses as priors, and a marginalization prior (Schur complement) on what
// states leaving the window knew, so nothing learnt is thrown away.
//
// Internal C++ interface of the `smoother` plugin; only the C ABI crosses the .so boundary.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "robust_loss.hpp"
#include "swarmloc/estimator_abi.h"

namespace swarmloc::smoother {

using plugin_common::Loss;

struct Options {
  // States older than this (s, before the newest measurement) are marginalized into the prior.
  double window_s = 5.0;
  // A unit's states lie on a grid of times this far apart (s); a reading between two of them
  // sees the unit's pose interpolated linearly between them. Finer follows turns closer and
  // costs more: the window holds window_s / state_interval_s states per unit.
  double state_interval_s = 0.5;
  // Random-walk densities of the motion model between consecutive states dt apart:
  double speed_noise = 5000.0;  // mm²/s³: Var(Δv) = q·dt (a robot stops and starts)
  double heading_noise = 0.1;   // rad²/s: Var(Δφ) = q·dt (on-the-spot turns)
  // Along and lateral are wider than a robot's slip: they also absorb the readings' timing
  // and the unmodelled start of a turn (tuned on replayed swarm logs, docs/estimators.md).
  double along_noise = 4000.0;   // mm²/s: position along the heading beyond v·dt
  double lateral_noise = 250.0;  // mm²/s: sideways slip (differential drive: none)
  // A unit's first state: speed prior around 0 (mm/s), and the heading's (rad) while nothing
  // has fixed it.
  double initial_speed_sigma = 150.0;
  // The robots drive forwards: a speed below zero costs (v/10 mm/s)². Without it a heading off
  // by π with v < 0 explains the motion as well as the truth.
  bool forward_only = true;
  Loss loss = Loss::kHuber;
  double loss_scale = 3.0;  // in measurement σ
  // A reading whose squared whitened residual (2 dof), σ grown by gate_slack_mm of the ends'
  // own uncertainty, exceeds this is rejected for the solve: a reading of the wrong unit.
  double gate = 13.82;
  double gate_slack_mm = 100.0;
  int max_iterations = 10;
  // A reading of a placed target implying a heading this far (rad) from the state's, agreed by
  // another reading of the same unit and consistent in range, re-seeds the heading before the
  // solve: Gauss-Newton cannot climb back from a heading π off.
  double reseed_heading_rad = 0.5;
  // A unit whose position σ at the output time exceeds this (mm; 0 = never) is unresolved.
  double drop_sigma_mm = 1500.0;
  // A unit (or landmark) with at least this many readings of the last reinit_span_s seconds
  // rejected by the last solve, more than half of its readings there, is lost (placed on an
  // outlier, or by a unit with a wrong heading): the gate would reject its correct readings
  // forever. Its variables are removed (marginalized out of the prior) and it is placed again
  // from its newest readings. 0 = never.
  int reinit_after = 4;
  double reinit_span_s = 2.0;
};

// Parses a params JSON object (keys as the Options fields; "loss": "none"/"huber"/"cauchy").
// Unknown keys are errors naming the key.
bool parse_options(const char* params_json, Options& options, std::string& error);

struct Stats {
  std::uint64_t solves = 0;
  std::uint64_t measurements = 0;           // distinct readings taken in
  std::uint64_t duplicates = 0;             // seen again in an overlapping window
  std::uint64_t stale = 0;                  // older than the marginalized horizon
  std::uint64_t rejected = 0;               // distinct readings the gate rejected at least once
  std::uint64_t rejected_now = 0;           // rejected in the last solve
  std::uint64_t outliers_marginalized = 0;  // marginalized while rejected: never used
  std::uint64_t marginalized_states = 0;
  std::uint64_t headings_reseeded = 0;
  std::uint64_t bootstrapped = 0;  // units placed by two of their own readings
  std::uint64_t replaced = 0;      // lost units removed and placed again (Options::reinit_after)
  std::uint64_t iterations = 0;    // Gauss-Newton iterations, all solves
  std::uint32_t variables = 0;     // in the last solve
  std::uint32_t prior_variables = 0;
};

class Smoother {
 public:
  explicit Smoother(Options options) : options_(options) {}

  // Takes in the problem's readings not seen before, solves the window, marginalizes what left
  // it and writes every node's estimate at problem.t (the newest state predicted forward).
  bool solve(const swl_problem& problem, swl_solution& out, std::string& error);

  // The window's estimate at a past time t (the smoothed, non-causal answer): each unit's pose
  // interpolated between its states around t (the newest marginalized one included), as the
  // reading factors see it; landmarks as solved. Every unknown unit is unresolved once t is
  // older than the marginalized horizon (the instant left the window); before that, a unit is
  // unresolved where it has no state at or before t (it was not placed then, or was placed
  // again since: replaced) or none within state_interval_s after it. Covariances are not
  // computed (zeros). Changes nothing. False only for a
  // problem that fails validation.
  bool smoothed(const swl_problem& problem, double t, swl_solution& out, std::string& error) const;

  [[nodiscard]] const Stats& stats() const { return stats_; }

  enum class Kind { kUnit, kAnchor, kLandmark };
  struct State {
    std::uint64_t id = 0;
    double t = 0.0;
    Eigen::Vector4d x = Eigen::Vector4d::Zero();  // unit: x, y, φ, v; anchor x, y, φ; landmark x, y
    int var = -1;                                 // first variable in this solve, -1 fixed
    bool head_prior = false;  // a chain's first state with nothing before it: weak priors
  };
  struct Node {
    Kind kind = Kind::kUnit;
    bool has_heading = false;  // a unit: a reading of its own fixed its heading
    bool fixed = false;        // an anchor known exactly: no variables
    Eigen::Vector3d prior_mean = Eigen::Vector3d::Zero();  // an anchor's given pose
    Eigen::Matrix3d prior_information = Eigen::Matrix3d::Zero();
    std::vector<State> states;  // by time; one for anchors and landmarks
    // A unit's newest state marginalized so far, as it was then: the smoothed answer between
    // it and the oldest state left in the window is interpolated from it.
    std::optional<State> gone;
  };
  // Where a reading's end is: between states s0 and s1 (ids; s1 = 0 when the reading is at
  // s0's time, or the end is an anchor or landmark) at fraction alpha of the interval.
  struct End {
    std::uint64_t s0 = 0, s1 = 0;
    double alpha = 0.0;
  };
  struct Reading {
    std::string from, to;  // node keys
    swl_measurement m{};
    End from_at, to_at;  // s0 = 0 until both ends are placed
    bool rejected = false;
    bool ever_rejected = false;
    [[nodiscard]] bool placed() const { return from_at.s0 != 0; }
    [[nodiscard]] bool touches(const std::unordered_set<std::uint64_t>& ids) const {
      return ids.count(from_at.s0) || ids.count(from_at.s1) || ids.count(to_at.s0) ||
             ids.count(to_at.s1);
    }
    template <class F>
    void each_state(F&& f) const {
      for (std::uint64_t id : {from_at.s0, from_at.s1, to_at.s0, to_at.s1})
        if (id != 0) f(id);
    }
  };

 private:
  struct VarRef {
    std::uint64_t state;
    int component;
  };
  struct Prior {
    std::vector<VarRef> vars;
    Eigen::MatrixXd h;
    Eigen::VectorXd g;   // minus the gradient at x0
    Eigen::VectorXd x0;  // linearization point
  };

  void reset();
  bool sync_known_units(const swl_problem& problem);
  void take_in(const swl_problem& problem);
  void replace_lost_units();
  void remove_node(const std::string& key);
  void place_nodes();
  bool two_point(const std::string& unit, double t);
  void attach_states();
  void reseed_headings();
  [[nodiscard]] bool pose_at(const std::string& key, double t, Eigen::Vector3d& pose) const;
  End end_at(const std::string& key, double t);
  std::uint64_t state_on_grid(Node& n, const std::string& key, double t);
  [[nodiscard]] double grid_floor(double t) const;
  Node& new_unit(const std::string& key, const Eigen::Vector3d& pose, double t, bool heading);

  std::map<std::string, Node> nodes_;
  std::vector<Reading> readings_;
  std::unordered_map<std::string, double> seen_;  // keys of readings taken in → their t
  Prior prior_;
  double horizon_ = -std::numeric_limits<double>::infinity();
  std::uint64_t next_id_ = 1;
  Options options_;
  Stats stats_;
  friend class Solver;
};

}  // namespace swarmloc::smoother
