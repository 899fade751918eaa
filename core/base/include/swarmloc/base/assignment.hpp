// Base-side target assignment (the moving swarm): every few seconds the base station
// re-chooses whom each unit ranges, from its own latest pose estimates, and tells the unit by
// naming those targets in the unit's schedule slots ("in this window you may fire at A, B or
// C"). A unit restricts its target cycle to the targets its schedule names (runtime).
//
// Why the base and not the unit: a unit reads only its own pose and schedule (the broker's ACL),
// so it cannot know where the others are; the base sees the whole graph, so it can
// make sure every estimated unit is measured by someone, and it already owns the LiDAR
// schedule, whose groups (no two facing units fire together, §5.3.1) must follow the targets.
//
// The choice, per unit i with a position estimate: among the targets i can detect (its
// configured candidates), those within [min_range, max_range] of i whose line of sight no
// other unit's landmark blocks, ordered by what a reading i → j is worth: the information it
// brings each estimated end, log(1 + σ²/r) as for a scalar Gaussian, with σ² the end's
// position variance and r the reading's own error at that range,
//   σ_m(d)² = σ_ρ(d)² + (σ_θ·d)²
// (σ_ρ ≈ 25 mm below 5 m, rising to ~100 mm at 8 m; σ_θ ≈ 0.002 rad), plus the
// other end's variance. A reading places j only when i has a heading; a unit without one
// gains its heading from it (a far target fixes a heading better). So an anchor is sent to
// the most uncertain units in view and never to another anchor, an uncertain unit to the
// anchors. The current targets' worth is divided by the hysteresis so a unit is not sent back
// and forth between two similar choices (each switch costs a search and an acquisition).
// Then a coverage pass: an estimated unit that no full-pose unit targets is given to the
// best-placed unit with a full pose that can see it (a measurement FROM a placed unit is what
// starts or restores a track of an unplaced one).
// Last the bootstrap: a unit the base cannot place at all is handed to a placed unit with a
// full pose that is not searching for another one: one it ranged lately if any (it is in range
// and in sight of it), else anchors first; its search sweep finds it
// wherever it is in range, and that unit keeps looking for it (one such target per unit)
// until it is placed. The unplaced unit itself ranges its searcher first (the mutual pair
// that places it with its heading, §3.3), then the placed nodes it lists: two readings of
// placed nodes place it on their own (the tracker's two-point alignment).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::base {

struct AssignmentConfig {
  bool enabled = false;
  int targets_per_unit = 3;
  double period_s = 5.0;
  double min_range_mm = 500.0;  // LIDAR-Lite v3 working range 0.5–40 m; the thesis uses ≤ 8 m
  double max_range_mm = 8000.0;
  double clearance_mm = 150.0;  // a sight line closer than this to another landmark is blocked
  double hysteresis = 0.7;      // a current target's cost is scaled by this when compared
  double max_speed_mm_s =
      150.0;  // ages an estimate that stopped being updated (thesis robots ≤ 0.15 m/s)
  // An estimated node this uncertain (σ, aged) is lost: no search can be aimed at it nor its
  // range judged, so it is treated as unplaced (the bootstrap has it searched for). A quarter
  // of the 8 m working range.
  double lost_sigma_mm = 2000.0;
  double sigma_rho_mm = 25.0;  // measurement model of the cost
  double sigma_theta_rad = 0.002;

  [[nodiscard]] hal::Status validate(std::string_view source) const;
};

// What the base knows about one node when it assigns.
struct NodeState {
  std::string id;
  bool known = false;  // an anchor: its pose is given
  bool has_position = false;
  bool has_heading = false;  // full pose (it can be the measuring end of a useful reading)
  double x_mm = 0, y_mm = 0;
  double sigma_mm = 0;  // sqrt(trace of the position covariance), aged
  // Whom it ranged lately (the base's window), newest first: proof that it sees them, and is
  // in their range, whether or not anyone can place it.
  std::vector<std::string> ranged;
};

struct AssignedUnit {
  std::string id;
  std::vector<std::string> candidates;  // whom it can detect; empty: every other node
  std::vector<std::string> current;     // its targets now
};

// The new target list of every unit in `units` (same order), each at most
// config.targets_per_unit long. Deterministic.
std::vector<std::vector<std::string>> assign_targets(const std::vector<AssignedUnit>& units,
                                                     const std::vector<NodeState>& nodes,
                                                     const AssignmentConfig& config);

// True when the segment a–b passes within `clearance` of point p (strictly between the ends).
bool sight_blocked(double ax, double ay, double bx, double by, double px, double py,
                   double clearance);

}  // namespace swarmloc::base
