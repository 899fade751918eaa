#include "swarmloc/sim/world.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "swarmloc/dynamixel/angle.hpp"

namespace swarmloc::sim {

using geometry::bearing;
using geometry::distance;
using geometry::Pose2;
using geometry::wrap_angle;

namespace {

using hal::ErrorKind;

constexpr int kSubRays = 21;                         // across the 0.008 rad beam
constexpr double kLandmarkReflectance = 0.8;         // matte coloured paper
constexpr double kWeakEnergy = 0.7 / (40.0 * 40.0);  // 70 % target at the 40 m rated range
constexpr double kServoStepRad = dxl::kRadPerStep;   // 4096 steps/rev (§3.4.2.2)

// Smallest t > 0 with |o + t d - c| = r, or +inf.
double ray_circle(Eigen::Vector2d o, Eigen::Vector2d d, Eigen::Vector2d c, double r) {
  const double ox = o.x() - c.x(), oy = o.y() - c.y();
  const double b = ox * d.x() + oy * d.y();
  const double cc = ox * ox + oy * oy - r * r;
  const double disc = b * b - cc;
  if (disc < 0) return std::numeric_limits<double>::infinity();
  const double s = std::sqrt(disc);
  const double t0 = -b - s, t1 = -b + s;
  if (t0 > 1e-6) return t0;
  if (t1 > 1e-6 && cc > 0) return t1;
  return std::numeric_limits<double>::infinity();
}

// Distance to the room wall along d from inside, and the cosine of incidence.
std::pair<double, double> ray_room(Eigen::Vector2d o, Eigen::Vector2d d, const Room& room) {
  double best = std::numeric_limits<double>::infinity(), cosine = 1.0;
  auto consider = [&](double t, double c) {
    if (t > 1e-6 && t < best) {
      best = t;
      cosine = c;
    }
  };
  if (d.x() > 0) consider((room.x_max - o.x()) / d.x(), d.x());
  if (d.x() < 0) consider((room.x_min - o.x()) / d.x(), -d.x());
  if (d.y() > 0) consider((room.y_max - o.y()) / d.y(), d.y());
  if (d.y() < 0) consider((room.y_min - o.y()) / d.y(), -d.y());
  return {best, cosine};
}

}  // namespace

hal::Result<Hsv> colour_by_name(std::string_view name) {
  struct Named {
    std::string_view name;
    Hsv hsv;
  };
  // OpenCV hue scale (0..179), the detector's.
  static constexpr std::array<Named, 9> kColours{{{"red", {0, 230, 200}},
                                                  {"orange", {12, 230, 220}},
                                                  {"yellow", {28, 220, 220}},
                                                  {"green", {60, 220, 170}},
                                                  {"cyan", {90, 220, 190}},
                                                  {"blue", {118, 230, 180}},
                                                  {"purple", {138, 200, 170}},
                                                  {"magenta", {155, 220, 200}},
                                                  {"pink", {168, 160, 230}}}};
  for (const auto& c : kColours)
    if (c.name == name) return c.hsv;
  return hal::make_error(
      ErrorKind::not_found,
      fmt::format(
          "colour '{}' unknown (red, orange, yellow, green, cyan, blue, purple, magenta, pink)",
          name));
}

World::World(Room room, CameraModel camera)
    : room_(room),
      camera_(camera),
      clock_(std::make_unique<hal::ManualClock>(hal::TimePoint{kWorldClockStart})),
      start_(clock_->now()),
      head_mutex_(std::make_unique<std::mutex>()) {
  // Pixel noise is read from a fixed table at a random offset per row: a frame gets fresh
  // looking noise for the cost of one add per byte (a frame must render in a few ms).
  std::mt19937_64 rng(0x5eed);
  std::normal_distribution<double> n(0.0, camera_.noise_sigma);
  noise_.resize((1u << 16) + 4u * camera_.width);
  for (auto& v : noise_) v = static_cast<std::int8_t>(std::clamp(std::lround(n(rng)), -100L, 100L));
}

hal::TimePoint World::now() const {
  return (view_ ? view_->now() : clock_->now()) - look_back_;
}

double World::time_s() const {
  return std::chrono::duration<double>(now() - start_).count();
}

static bool id_taken(const std::vector<UnitSpec>& u, const std::vector<LandmarkSpec>& l,
                     std::string_view id) {
  return std::any_of(u.begin(), u.end(), [&](const auto& x) { return x.id == id; }) ||
         std::any_of(l.begin(), l.end(), [&](const auto& x) { return x.id == id; });
}

hal::Status World::add_unit(UnitSpec unit) {
  if (unit.id.empty()) return hal::make_error(ErrorKind::invalid_argument, "unit: empty id");
  if (id_taken(units_, landmarks_, unit.id))
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("unit '{}': id already used", unit.id));
  units_.push_back(std::move(unit));
  std::lock_guard lock(*head_mutex_);
  head_angle_.push_back(0.0);
  firing_.push_back(false);
  return {};
}

hal::Status World::add_landmark(LandmarkSpec landmark) {
  if (landmark.id.empty())
    return hal::make_error(ErrorKind::invalid_argument, "landmark: empty id");
  if (id_taken(units_, landmarks_, landmark.id))
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("landmark '{}': id already used", landmark.id));
  landmarks_.push_back(std::move(landmark));
  return {};
}

const UnitSpec* World::unit(std::string_view id) const {
  auto it = std::find_if(units_.begin(), units_.end(), [&](const auto& u) { return u.id == id; });
  return it == units_.end() ? nullptr : &*it;
}

Eigen::Vector2d World::carried_position(const Carrier& c, Eigen::Vector2d /*fallback*/) const {
  return c.path.pose_at(time_s() - c.start_s).to_world(c.mount_mm);
}

hal::Result<Pose2> World::unit_pose(std::string_view id) const {
  const UnitSpec* u = unit(id);
  if (!u)
    return hal::make_error(ErrorKind::not_found, fmt::format("unit '{}' not in the world", id));
  if (!u->carrier) return u->pose;
  const Pose2 robot = u->carrier->path.pose_at(time_s() - u->carrier->start_s);
  const Eigen::Vector2d p = robot.to_world(u->carrier->mount_mm);
  return Pose2{p.x(), p.y(), robot.phi_rad};
}

hal::Result<Eigen::Vector2d> World::landmark_position(std::string_view id) const {
  if (unit(id)) return unit_pose(id)->position();
  auto it =
      std::find_if(landmarks_.begin(), landmarks_.end(), [&](const auto& l) { return l.id == id; });
  if (it == landmarks_.end())
    return hal::make_error(ErrorKind::not_found, fmt::format("landmark '{}' not in the world", id));
  return it->carrier ? carried_position(*it->carrier, it->position) : it->position;
}

hal::Status World::place_landmark(std::string_view id, Eigen::Vector2d position) {
  auto it =
      std::find_if(landmarks_.begin(), landmarks_.end(), [&](const auto& l) { return l.id == id; });
  if (it == landmarks_.end())
    return hal::make_error(ErrorKind::not_found, fmt::format("landmark '{}' not in the world", id));
  if (it->carrier)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("landmark '{}' rides a robot", id));
  it->position = position;
  return {};
}

hal::Status World::set_unit_pose(std::string_view id, Pose2 pose) {
  auto it = std::find_if(units_.begin(), units_.end(), [&](const auto& u) { return u.id == id; });
  if (it == units_.end())
    return hal::make_error(ErrorKind::not_found, fmt::format("unit '{}' not in the world", id));
  if (it->carrier)
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("unit '{}' rides a robot", id));
  it->pose = pose;
  return {};
}

hal::Status World::set_head_angle(std::string_view id, double angle_rad) {
  const UnitSpec* u = unit(id);
  if (!u)
    return hal::make_error(ErrorKind::not_found, fmt::format("unit '{}' not in the world", id));
  if (!std::isfinite(angle_rad))
    return hal::make_error(ErrorKind::invalid_argument, "head angle: not finite");
  std::lock_guard lock(*head_mutex_);
  head_angle_[static_cast<std::size_t>(u - units_.data())] = wrap_angle(angle_rad);
  return {};
}

hal::Status World::set_lidar_firing(std::string_view id, bool firing) {
  const UnitSpec* u = unit(id);
  if (!u)
    return hal::make_error(ErrorKind::not_found, fmt::format("unit '{}' not in the world", id));
  std::lock_guard lock(*head_mutex_);
  firing_[static_cast<std::size_t>(u - units_.data())] = firing;
  return {};
}

double World::head_angle(std::string_view id) const {
  const UnitSpec* u = unit(id);
  if (!u) return 0.0;
  std::lock_guard lock(*head_mutex_);
  return head_angle_[static_cast<std::size_t>(u - units_.data())];
}

std::vector<World::Cylinder> World::cylinders_except(std::string_view id) const {
  std::vector<Cylinder> out;
  out.reserve(units_.size() + landmarks_.size());
  for (const auto& u : units_)
    if (u.id != id) out.push_back({&u.id, unit_pose(u.id)->position(), &u.look});
  for (const auto& l : landmarks_)
    out.push_back(
        {&l.id, l.carrier ? carried_position(*l.carrier, l.position) : l.position, &l.look});
  return out;
}

hal::Result<BeamResult> World::cast_beam(std::string_view id, double head_angle_rad) const {
  SWARMLOC_TRY_ASSIGN(const auto pose, unit_pose(id));
  const Eigen::Vector2d o = pose.position();
  const double centre = pose.phi_rad + head_angle_rad;
  const auto cyl = cylinders_except(id);

  BeamResult r;
  double e_sum = 0, e_range = 0, e_landmark = 0;
  for (int i = 0; i < kSubRays; ++i) {
    const double a = centre + kBeamDivergenceRad * (static_cast<double>(i) / (kSubRays - 1) - 0.5);
    const Eigen::Vector2d d{std::cos(a), std::sin(a)};
    double best = std::numeric_limits<double>::infinity();
    const Cylinder* hit = nullptr;
    for (const auto& c : cyl) {
      const double t = ray_circle(o, d, c.c, c.look->radius_mm);
      if (t < best) {
        best = t;
        hit = &c;
      }
    }
    double cosine = 1.0, reflectance = kLandmarkReflectance;
    if (hit) {
      const Eigen::Vector2d p{o.x() + best * d.x(), o.y() + best * d.y()};
      cosine = std::abs(((p.x() - hit->c.x()) * d.x() + (p.y() - hit->c.y()) * d.y()) /
                        hit->look->radius_mm);
    } else {
      auto [t, c] = ray_room(o, d, room_);
      best = t;
      cosine = c;
      reflectance = room_.reflectance;
    }
    if (i == kSubRays / 2) r.hit = hit ? *hit->id : "";
    if (!std::isfinite(best) || best > kLidarMaxRangeMm) continue;
    // Lambertian return falls with cos(incidence) / range²: the round cylinder sends less back
    // than the flat panel of the characterization (§5.1.2).
    const double m = std::max(best, 10.0) / 1000.0;
    const double e = reflectance * cosine / (m * m);
    e_sum += e;
    e_range += e * best;
    if (hit) e_landmark += e;
  }
  r.energy = e_sum / kSubRays;
  r.weak = r.energy < kWeakEnergy;
  r.range_mm = e_sum > 0 ? e_range / e_sum : 0.0;
  r.landmark_fraction = e_sum > 0 ? e_landmark / e_sum : 0.0;

  // Two LiDARs facing each other interfere (§5.3.1): this beam points at another unit whose
  // own firing beam points back here.
  std::vector<double> heads;
  std::vector<bool> firing;
  {
    std::lock_guard lock(*head_mutex_);
    heads = head_angle_;
    firing = firing_;
  }
  for (std::size_t k = 0; k < units_.size(); ++k) {
    const UnitSpec& other = units_[k];
    if (other.id == id || !firing[k]) continue;
    const Pose2 op = *unit_pose(other.id);
    const double dist = distance(o, op.position());
    if (dist < 1.0) continue;
    const double tol = 0.5 * kBeamDivergenceRad + std::atan(other.look.radius_mm / dist);
    const bool we_aim = std::abs(wrap_angle(centre - bearing(o, op.position()))) < tol;
    const bool they_aim =
        std::abs(wrap_angle(op.phi_rad + heads[k] - bearing(op.position(), o))) < tol;
    if (we_aim && they_aim) r.interfered = true;
  }
  return r;
}

hal::Result<double> World::true_range_mm(std::string_view id, double head_angle_rad) const {
  SWARMLOC_TRY_ASSIGN(const BeamResult b, cast_beam(id, head_angle_rad));
  if (b.weak)
    return hal::make_error(ErrorKind::timeout,
                           fmt::format("unit '{}': no usable return (weak)", id));
  return b.range_mm;
}

int World::lidar_reading_cm(const UnitSpec& u, const BeamResult& beam, std::mt19937_64& rng) const {
  if (beam.weak) return 1;
  const double d = beam.range_mm;
  double cm = u.noise.lidar.reading_cm(d);
  if (beam.interfered) {
    // The other unit's pulses correlate anywhere in the window: any value up to the truth.
    std::uniform_real_distribution<double> any(1.0, std::max(2.0, cm));
    return static_cast<int>(std::lround(any(rng)));
  }
  if (beam.landmark_fraction > 0.5 && u.noise.weak_return_rate > 0) {
    const double p = std::min(1.0, u.noise.weak_return_rate * std::pow(d / 5000.0, 2));
    if (std::bernoulli_distribution(p)(rng)) return 1;
  }
  cm += std::normal_distribution<double>(0.0, u.noise.lidar.sigma_reading_cm(d))(rng);
  return std::max(1, static_cast<int>(std::lround(cm)));  // the LIDAR-Lite reports whole cm
}

std::optional<double> World::project_u(std::string_view id, double head_angle_rad,
                                       Eigen::Vector2d point) const {
  auto pose = unit_pose(id);
  if (!pose) return std::nullopt;
  const double a = pose->phi_rad + head_angle_rad;
  const double dx = point.x() - pose->x_mm, dy = point.y() - pose->y_mm;
  const double fwd = std::cos(a) * dx + std::sin(a) * dy;
  const double left = -std::sin(a) * dx + std::cos(a) * dy;
  if (fwd <= 1.0) return std::nullopt;
  return 0.5 * camera_.width - camera_.focal_px() * left / fwd;
}

hal::Result<SyntheticMeasurement> synthesize_measurement(const World& world, std::string_view from,
                                                         std::string_view to,
                                                         std::mt19937_64& rng) {
  const UnitSpec* u = world.unit(from);
  if (!u)
    return hal::make_error(ErrorKind::not_found, fmt::format("unit '{}' not in the world", from));
  auto pose = world.unit_pose(from);
  SWARMLOC_TRY_ASSIGN(const auto target, world.landmark_position(to));
  SyntheticMeasurement m;
  m.true_rho_mm = distance(pose->position(), target);
  m.true_theta_rad = wrap_angle(bearing(pose->position(), target) - pose->phi_rad);
  m.sigma_theta_rad = u->noise.angle.sigma_at(m.true_rho_mm);
  // The head settles at the detector's estimate; the encoder reports whole servo steps.
  const double head =
      m.true_theta_rad + std::normal_distribution<double>(0.0, m.sigma_theta_rad)(rng);
  m.theta_rad = wrap_angle(std::round(head / kServoStepRad) * kServoStepRad);
  SWARMLOC_TRY_ASSIGN(const BeamResult beam, world.cast_beam(from, m.theta_rad));
  const int cm = world.lidar_reading_cm(*u, beam, rng);
  m.weak = cm <= 1;
  const double d_m = u->noise.distance_mm_from_cm(cm);
  const double radius = [&] {
    if (const UnitSpec* t = world.unit(to)) return t->look.radius_mm;
    for (const auto& l : world.landmarks())
      if (l.id == to) return l.look.radius_mm;
    return kLandmarkRadiusMm;
  }();
  m.rho_mm = d_m + radius;
  m.sigma_rho_mm = u->noise.range_sigma_mm(std::max(d_m, 0.0));
  return m;
}

}  // namespace swarmloc::sim
