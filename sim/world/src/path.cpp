#include "swarmloc/sim/path.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace swarmloc::sim {

using geometry::bearing;
using geometry::distance;
using geometry::Pose2;
using geometry::wrap_angle;

hal::Result<Path> Path::create(std::vector<Eigen::Vector2d> waypoints, SpeedProfile profile) {
  using hal::ErrorKind;
  if (waypoints.size() < 2)
    return hal::make_error(ErrorKind::invalid_argument, "path.waypoints: at least two needed");
  if (!(profile.max_speed_mm_s > 0) || !(profile.accel_mm_s2 > 0) ||
      !(profile.turn_rate_rad_s > 0) || !(profile.dwell_s >= 0))
    return hal::make_error(
        ErrorKind::invalid_argument,
        "path: max_speed_mm_s, accel_mm_s2 and turn_rate_rad_s must be > 0, dwell_s >= 0");
  for (std::size_t i = 1; i < waypoints.size(); ++i)
    if (distance(waypoints[i], waypoints[i - 1]) < 1e-6)
      return hal::make_error(ErrorKind::invalid_argument,
                             fmt::format("path.waypoints[{}]: repeats the previous point", i));

  Path p;
  p.waypoints_ = std::move(waypoints);
  p.profile_ = profile;
  double t = 0.0;
  Pose2 pose{p.waypoints_[0].x(), p.waypoints_[0].y(), bearing(p.waypoints_[0], p.waypoints_[1])};
  for (std::size_t i = 1; i < p.waypoints_.size(); ++i) {
    const Eigen::Vector2d to = p.waypoints_[i];
    const double heading = bearing(pose.position(), to);
    const double dphi = wrap_angle(heading - pose.phi_rad);
    if (std::abs(dphi) > 1e-9) {
      Segment d{Segment::dwell, t, t + profile.dwell_s, pose};
      p.segments_.push_back(d);
      t = d.t1;
      Segment turn{Segment::turn, t, t + std::abs(dphi) / profile.turn_rate_rad_s, pose};
      turn.heading_to = pose.phi_rad + dphi;
      p.segments_.push_back(turn);
      t = turn.t1;
      pose.phi_rad = heading;
      Segment d2{Segment::dwell, t, t + profile.dwell_s, pose};
      p.segments_.push_back(d2);
      t = d2.t1;
    }
    // Trapezoid (or triangle when the leg is too short to reach max speed).
    const double len = distance(pose.position(), to);
    const double a = profile.accel_mm_s2;
    double v = profile.max_speed_mm_s;
    double t_acc = v / a;
    double duration = 0.0;
    if (v * t_acc >= len) {
      v = std::sqrt(len * a);
      t_acc = v / a;
      duration = 2 * t_acc;
    } else {
      duration = 2 * t_acc + (len - v * t_acc) / v;
    }
    Segment drive{Segment::drive, t, t + duration, pose};
    drive.to = to;
    drive.length = len;
    drive.v_peak = v;
    drive.t_acc = t_acc;
    p.segments_.push_back(drive);
    t = drive.t1;
    pose = Pose2{to.x(), to.y(), heading};
  }
  return p;
}

hal::Result<Path> Path::zigzag(Eigen::Vector2d start, double leg_mm, double step_mm, int legs,
                               SpeedProfile profile) {
  if (legs < 1 || !(leg_mm > 0) || !(step_mm > 0))
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "zigzag: legs >= 1, leg_mm > 0 and step_mm > 0 needed");
  std::vector<Eigen::Vector2d> w{start};
  Eigen::Vector2d p = start;
  for (int i = 0; i < legs; ++i) {
    p.y() += (i % 2 == 0 ? leg_mm : -leg_mm);
    w.push_back(p);
    if (i + 1 < legs) {
      p.x() += step_mm;
      w.push_back(p);
    }
  }
  return create(std::move(w), profile);
}

namespace {
// Distance covered after `tau` seconds into a trapezoid drive.
double covered(double tau, double len, double v, double t_acc, double a, double duration) {
  tau = std::clamp(tau, 0.0, duration);
  if (tau <= t_acc) return 0.5 * a * tau * tau;
  const double t_dec = duration - t_acc;
  if (tau <= t_dec) return 0.5 * v * t_acc + v * (tau - t_acc);
  const double r = duration - tau;
  return len - 0.5 * a * r * r;
}
}  // namespace

Pose2 Path::pose_at(double t_s) const {
  if (segments_.empty()) return {};
  if (t_s <= 0) return segments_.front().from;
  auto it = std::lower_bound(segments_.begin(), segments_.end(), t_s,
                             [](const Segment& s, double t) { return s.t1 < t; });
  if (it == segments_.end()) {
    const Eigen::Vector2d end = waypoints_.back();
    return Pose2{end.x(), end.y(),
                 segments_.back().kind == Segment::drive
                     ? bearing(segments_.back().from.position(), end)
                     : segments_.back().from.phi_rad};
  }
  const Segment& s = *it;
  const double tau = t_s - s.t0;
  switch (s.kind) {
    case Segment::dwell:
      return s.from;
    case Segment::turn: {
      const double f = std::clamp(tau / (s.t1 - s.t0), 0.0, 1.0);
      return Pose2{s.from.x_mm, s.from.y_mm,
                   wrap_angle(s.from.phi_rad + f * (s.heading_to - s.from.phi_rad))};
    }
    case Segment::drive: {
      const double d = covered(tau, s.length, s.v_peak, s.t_acc, profile_.accel_mm_s2, s.t1 - s.t0);
      const double f = s.length > 0 ? d / s.length : 1.0;
      return Pose2{s.from.x_mm + f * (s.to.x() - s.from.x_mm),
                   s.from.y_mm + f * (s.to.y() - s.from.y_mm), s.from.phi_rad};
    }
  }
  return s.from;
}

double Path::speed_at(double t_s) const {
  auto it = std::lower_bound(segments_.begin(), segments_.end(), t_s,
                             [](const Segment& s, double t) { return s.t1 < t; });
  if (it == segments_.end() || t_s < 0 || it->kind != Segment::drive) return 0.0;
  const double tau = t_s - it->t0, duration = it->t1 - it->t0;
  if (tau < it->t_acc) return profile_.accel_mm_s2 * tau;
  if (tau > duration - it->t_acc) return profile_.accel_mm_s2 * std::max(0.0, duration - tau);
  return it->v_peak;
}

}  // namespace swarmloc::sim
