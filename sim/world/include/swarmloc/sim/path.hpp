// A robot path: waypoints driven in straight legs. At every corner the robot stops and
// turns on the spot (thesis §5.2.1: "At the corners of the zig-zag path, the robot first
// stops and turns around in the same position"), and each leg follows a trapezoidal speed
// profile up to the maximum speed (0.10 or 0.15 m/s in §5.2, Fig. 5.22).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "swarmloc/geometry/pose2.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::sim {

struct SpeedProfile {
  double max_speed_mm_s = 100.0;
  double accel_mm_s2 = 100.0;
  double turn_rate_rad_s = 0.6;
  double dwell_s = 0.5;  // standing still at each corner before and after turning
};

class Path {
 public:
  // At least two waypoints, no two consecutive ones equal; the robot starts at the first
  // one facing the second.
  static hal::Result<Path> create(std::vector<Eigen::Vector2d> waypoints, SpeedProfile profile);
  // The §5.2 zig-zag along the floor tile lines: legs of `leg_mm` along +y / -y alternately,
  // joined by steps of `step_mm` along +x, starting at `start`.
  static hal::Result<Path> zigzag(Eigen::Vector2d start, double leg_mm, double step_mm, int legs,
                                  SpeedProfile profile);

  [[nodiscard]] geometry::Pose2 pose_at(double t_s) const;  // clamps to the ends
  [[nodiscard]] double speed_at(double t_s) const;          // mm/s along the path
  [[nodiscard]] double duration_s() const { return segments_.empty() ? 0.0 : segments_.back().t1; }
  [[nodiscard]] const std::vector<Eigen::Vector2d>& waypoints() const { return waypoints_; }
  [[nodiscard]] const SpeedProfile& profile() const { return profile_; }

 private:
  struct Segment {
    enum Kind { dwell, turn, drive } kind;
    double t0, t1;
    geometry::Pose2 from;
    double heading_to = 0.0;                       // turn: final heading
    Eigen::Vector2d to = Eigen::Vector2d::Zero();  // drive: end point
    double length = 0.0;
    double v_peak = 0.0, t_acc = 0.0;
  };
  std::vector<Eigen::Vector2d> waypoints_;
  SpeedProfile profile_;
  std::vector<Segment> segments_;
};

}  // namespace swarmloc::sim
