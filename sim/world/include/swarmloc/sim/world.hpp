// The simulated world: sensor units (static, or carried by a robot following a Path),
// standalone landmarks, the floor of 304.8 mm tiles, the room walls behind everything, and
// simulated time on a hal::ManualClock. The device simulators ask it for the truth:
// cast_beam() for the LIDAR-Lite twin, render() for the camera twin; the XL430 twin tells
// it where each head points (set_head_angle).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmloc/geometry/pose2.hpp"
#include "swarmloc/geometry/thesis_constants.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/hal/video.hpp"
#include "swarmloc/parallel/pool.hpp"
#include "swarmloc/sim/noise.hpp"
#include "swarmloc/sim/path.hpp"

namespace swarmloc::sim {

// Thesis facts.
inline constexpr double kTileMm = 304.8;
using geometry::kLandmarkHeightMm;  // the landmark (§3.2.2)
using geometry::kLandmarkRadiusMm;
inline const Eigen::Vector2d kRobotMountMm{-220.8, 0.0};  // landmark on the Turtlebot (§5.2.1)
inline constexpr double kBeamDivergenceRad = 0.008;       // LIDAR-Lite v3
inline constexpr double kLidarMaxRangeMm = 40'000.0;
// The world's clock is the base station's: a machine up for 12 h when the run starts, so a
// unit's clock may be hours behind it as well as ahead (HarnessOptions::deployment) and still
// be a monotonic clock, never negative.
inline constexpr hal::Duration kWorldClockStart = std::chrono::hours{12};

// A colour in OpenCV HSV: hue 0..179, saturation and value 0..255.
struct Hsv {
  int h = 0, s = 255, v = 200;
};
hal::Result<Hsv> colour_by_name(
    std::string_view name);  // red, orange, yellow, green, cyan, blue, magenta, ...

struct LandmarkLook {
  Hsv top{0, 230, 200};       // upper section
  Hsv bottom{120, 230, 180};  // lower section
  double radius_mm = kLandmarkRadiusMm;
  double height_mm = kLandmarkHeightMm;
};

struct Carrier {
  Path path;
  Eigen::Vector2d mount_mm = kRobotMountMm;  // where the landmark/unit sits in the robot frame
  double start_s = 0.0;                      // world time the robot starts driving
};

struct UnitSpec {
  std::string id;
  geometry::Pose2 pose;  // used when not carried
  std::optional<Carrier> carrier;
  LandmarkLook look;
  UnitNoise noise;
  bool known = false;  // pose given to the base station (an anchor)
};

struct LandmarkSpec {
  std::string id;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  std::optional<Carrier> carrier;
  LandmarkLook look;
};

struct Room {  // axis-aligned walls: what the LiDAR hits behind the landmarks
  double x_min = -2000, y_min = -2000, x_max = 12000, y_max = 5000;
  double reflectance = 0.6;
  Hsv wall{20, 30, 170};
  Hsv floor{15, 40, 110};
};

struct CameraModel {
  std::uint32_t width = 1920;
  std::uint32_t height = 1080;
  double hfov_rad = geometry::kCameraHfovRad;
  double height_mm =
      100.0;  // optical centre above the landmark base (landmarks centred in the image)
  double noise_sigma = 3.0;  // pixel noise, 8-bit levels
  [[nodiscard]] double focal_px() const { return 0.5 * width / std::tan(0.5 * hfov_rad); }
};

struct BeamResult {
  bool weak = false;               // too little light came back: the LiDAR reads 1 cm
  bool interfered = false;         // another unit's LiDAR fires straight back at this one (§5.3.1)
  double range_mm = 0.0;           // to the reflecting surface(s), energy-weighted across the beam
  double landmark_fraction = 0.0;  // share of returned energy from the hit landmark
  double energy = 0.0;             // relative to a 100 % reflector filling the beam at 1 m
  std::string hit;                 // id of the landmark/unit the beam centre hits, "" for a wall
};

class World {
 public:
  World(Room room = {}, CameraModel camera = {});

  hal::Status add_unit(UnitSpec unit);
  hal::Status add_landmark(LandmarkSpec landmark);

  [[nodiscard]] hal::ManualClock& clock() { return *clock_; }
  [[nodiscard]] double time_s() const;  // since the world started, at the view clock
  // The instant the world is looked at (the view clock's now less the look-back), on the world
  // clock, and the world clock's reading when the world started.
  [[nodiscard]] hal::TimePoint now() const;
  [[nodiscard]] hal::TimePoint start() const { return start_; }
  // The instant the world is looked at. A harness that gives each unit its own clock (its
  // device I/O takes that unit's time, not everyone's) points this at the unit it steps, so
  // poses, beams and renders are that unit's now; nullptr (the default) is the world clock.
  void set_view_clock(const hal::Clock* clock) { view_ = clock; }
  // Looks at the world this long before the view clock's now: a camera frame delivered late
  // shows the world at its mid-exposure instant (the camera twin). 0 = now.
  void set_look_back(hal::Duration d) { look_back_ = d; }
  void advance(hal::Duration dt) { clock_->advance(dt); }

  [[nodiscard]] const std::vector<UnitSpec>& units() const { return units_; }
  [[nodiscard]] const std::vector<LandmarkSpec>& landmarks() const { return landmarks_; }
  [[nodiscard]] const Room& room() const { return room_; }
  [[nodiscard]] const CameraModel& camera() const { return camera_; }
  [[nodiscard]] const UnitSpec* unit(std::string_view id) const;

  // True pose of a unit / position of any landmark (unit ids are landmark ids too) now.
  [[nodiscard]] hal::Result<geometry::Pose2> unit_pose(std::string_view id) const;
  [[nodiscard]] hal::Result<Eigen::Vector2d> landmark_position(std::string_view id) const;
  // Moves a standalone landmark (the §5.1 grid placement).
  hal::Status place_landmark(std::string_view id, Eigen::Vector2d position);
  // A unit's pose without a carrier may be set directly (trials of one scenario).
  hal::Status set_unit_pose(std::string_view id, geometry::Pose2 pose);

  // Head state, written by the servo twin: angle in the unit frame and whether the LiDAR fires.
  // These three may be called from any thread while others query the world; adding
  // entities, place_landmark and set_unit_pose must not overlap queries.
  hal::Status set_head_angle(std::string_view unit, double angle_rad);
  hal::Status set_lidar_firing(std::string_view unit, bool firing);
  [[nodiscard]] double head_angle(std::string_view unit) const;

  // The LiDAR beam from `unit` at head angle `head_angle_rad` (unit frame): 0.008 rad
  // divergence sampled by sub-rays; each finds its nearest surface (landmark cylinders
  // other than the unit's own, else the room wall); the range is the return-energy-weighted
  // mix, so a beam half on the landmark and half on the wall reads long (§5.1.2).
  [[nodiscard]] hal::Result<BeamResult> cast_beam(std::string_view unit,
                                                  double head_angle_rad) const;
  [[nodiscard]] hal::Result<double> true_range_mm(std::string_view unit,
                                                  double head_angle_rad) const;

  // The raw LIDAR-Lite reading [cm] the unit's LiDAR gives for this beam (eq. 3.1 model,
  // weak return -> 1 cm, interference -> a random wrong value).
  [[nodiscard]] int lidar_reading_cm(const UnitSpec& unit, const BeamResult& beam,
                                     std::mt19937_64& rng) const;

  // Renders the unit's camera view at head angle `head_angle_rad` into a caller buffer
  // (uyvy: 2 bytes/pixel, bgr24: 3 bytes/pixel; stride >= width * bpp; size >= stride * height).
  // With a pool, its threads paint the rows; the frame is the same byte for byte (the noise's
  // row offsets are drawn from `rng` first, in row order).
  hal::Status render(std::string_view unit, double head_angle_rad, std::span<std::uint8_t> buffer,
                     hal::PixelFormat format, std::uint32_t stride, std::mt19937_64& rng,
                     parallel::Pool* pool = nullptr) const;

  // Pinhole projection of a landmark's centre for tests and the detector's ground truth:
  // horizontal pixel of the axis, or nullopt when behind the camera.
  [[nodiscard]] std::optional<double> project_u(std::string_view unit, double head_angle_rad,
                                                Eigen::Vector2d point) const;

 private:
  struct Cylinder {
    const std::string* id;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    const LandmarkLook* look;
  };
  std::vector<Cylinder> cylinders_except(std::string_view unit) const;
  Eigen::Vector2d carried_position(const Carrier& c, Eigen::Vector2d fallback) const;

  Room room_;
  CameraModel camera_;
  std::unique_ptr<hal::ManualClock> clock_;  // owned via pointer so a World can move
  const hal::Clock* view_ = nullptr;
  hal::TimePoint start_;
  std::vector<UnitSpec> units_;
  std::vector<LandmarkSpec> landmarks_;
  std::unique_ptr<std::mutex> head_mutex_;  // guards head_angle_ and firing_ (pointer: World moves)
  std::vector<double> head_angle_;
  std::vector<bool> firing_;
  hal::Duration look_back_{};
  mutable std::vector<std::int8_t> noise_;  // precomputed pixel noise (render)
};

// A thesis-noise measurement without the device stack: the head points at the true
// bearing plus angular error, the beam is cast from there (so partial hits and their bias
// happen), the reading goes through the unit's LiDAR model and is mapped back to mm.
struct SyntheticMeasurement {
  double rho_mm = 0.0;  // d_m + R: centre to centre
  double theta_rad = 0.0;
  double sigma_rho_mm = 0.0;
  double sigma_theta_rad = 0.0;
  bool weak = false;
  double true_rho_mm = 0.0;
  double true_theta_rad = 0.0;
};
// The camera twin's sensor noise on one row of bytes: row[i] = clamp(row[i] + noise[i], 0, 255)
// for i < n (render() adds it to every row; 16 bytes per instruction where SSE2 exists).
void add_noise_row(std::uint8_t* row, const std::int8_t* noise, std::size_t n) noexcept;

hal::Result<SyntheticMeasurement> synthesize_measurement(const World& world, std::string_view from,
                                                         std::string_view to, std::mt19937_64& rng);

}  // namespace swarmloc::sim
