// Servo controller (thesis §3.3.3): keep a detected landmark on the calibrated image column
// p_c so the LiDAR hits it, and sweep the head to search when nothing is detected.
//
// Track: goal = encoder(t_image) + bearing(p) in steps, where the encoder value is read from the
// time-stamped buffer at the image's timestamp (the image is older than the newest encoder
// reading: the head may have moved since). The thesis's (p - p_c)·F/R is the small-angle form
// of the pinhole bearing used here.
// Improvement asked for by thesis §6.3: an alpha-beta predictor on the target's absolute
// bearing compensates the detector latency and the target's angular velocity, so a moving
// landmark stays centred instead of trailing by (latency x speed).
// Search: step-and-dwell. Rotate one step (a fraction of the FOV so consecutive views overlap),
// wait until the head has settled, dwell long enough for the detector to converge, repeat;
// ceil(2 pi / step) steps cover the full circle.
// Pointing hint (the moving swarm): when the base station knows roughly where the
// target is, the search slews onto it first (even when it is in the image already: a target
// centred is detected more reliably than one near the edge), dwells, then tries ±1, ±2 …
// steps alternately around it until ±hint_sigmas·σ are covered, and only then sweeps blind —
// on from the last hinted stop, outward, then round the full circle like a search without a
// hint. A hint is spent by one search, or when the target is seen without one.
#pragma once

#include <cstdint>
#include <optional>

#include "swarmloc/control/head_servo.hpp"
#include "swarmloc/geometry/thesis_constants.hpp"
#include "swarmloc/sensing/measurement_buffer.hpp"
#include "swarmloc/vision/detector.hpp"

namespace swarmloc::control {

using hal::Duration;
using hal::TimePoint;
using sensing::BufferConfig;
using sensing::Lookup;
using sensing::MeasurementBuffer;
using sensing::NoData;

struct ControllerConfig {
  int image_width = 1920;
  double hfov_rad = geometry::kCameraHfovRad;  // See3CAM_130 (thesis §3.2.1)
  double centre_column_px = 959.5;  // p_c, calibrated with the laser spot (thesis §3.4.1)
  // Servo steps grow counter-clockwise seen from above (XL430 horn up), image x grows to the
  // right (clockwise): a landmark right of p_c needs fewer steps.
  int image_x_to_steps_sign = -1;
  // search
  double search_step_rad = 0.8 * geometry::kCameraHfovRad;  // 20 % overlap
  Duration dwell = std::chrono::milliseconds(700);  // thesis: "stops for a while" to converge
  int settle_tolerance_steps = 3;
  // A hinted search covers ±hint_sigmas·σ around the hint before it sweeps blind (3σ: a
  // Gaussian bearing error lies inside 99.7 % of the time).
  double hint_sigmas = 3.0;
  Duration lost_timeout = std::chrono::milliseconds(500);  // keep tracking through short losses
  // predictor (alpha-beta on the target bearing, steps and steps/s)
  bool predict = true;
  double alpha = 0.6;
  double beta = 0.15;
  Duration command_latency = std::chrono::milliseconds(20);  // bus write + servo response
  int deadband_steps = 1;                                    // smaller corrections are not sent

  [[nodiscard]] hal::Status validate() const;
};

// Bearing (rad, CCW positive) of image column p relative to the laser axis at p_c: the pixel
// term of the measurement θ = (enc − zero_step)·kRadPerStep + bearing.
[[nodiscard]] double column_to_bearing_rad(const ControllerConfig& config, double p);

enum class ControlMode : std::uint8_t { search, track };
std::string_view to_string(ControlMode m) noexcept;

struct ControlStep {
  ControlMode mode = ControlMode::search;
  std::optional<std::int32_t> goal_steps;  // set when a command was sent this step
  double target_steps = 0;                 // track: estimated target bearing at t_image
  double error_rad = 0;                    // track: bearing of the landmark from p_c
};

// Where a search should start: the head position with the target expected on p_c.
struct SearchHint {
  double goal_steps = 0;  // encoder steps (any real number: wrapped onto 0..4095)
  double sigma_rad = 0;   // 1-σ of the expected bearing, > 0
};

struct SearchStats {
  std::uint64_t searches = 0;        // searches started
  std::uint64_t hinted = 0;          // ... of them at a pointing hint
  std::uint64_t found_at_hint = 0;   // hinted ones that saw the target at the first (hinted) stop
  std::uint64_t hint_exhausted = 0;  // hinted ones that covered the hinted region and went on blind
};

class ServoController {
 public:
  ServoController(HeadServo& servo, const MeasurementBuffer& encoder, ControllerConfig config);

  // One controller update per detector output (the thesis runs the controller at the
  // detector's rate). `now` is the current time; the detection carries the image time.
  hal::Result<ControlStep> update(const vision::Detection& detection, hal::TimePoint now);

  // Bearing (rad, CCW positive) of image column p relative to the laser axis at p_c.
  [[nodiscard]] double column_to_bearing_rad(double p) const;
  [[nodiscard]] ControlMode mode() const noexcept { return mode_; }
  [[nodiscard]] int search_steps_per_revolution() const;
  [[nodiscard]] const ControllerConfig& config() const noexcept { return config_; }

  // The next search starts at `hint` (a search in progress starts over there). A hint comes
  // with a new visit, so it also ends a track hold (lost_timeout) on the previous target.
  // nullopt: the blind search, and nothing else changes. A hint is used by one search.
  void set_search_hint(std::optional<SearchHint> hint);
  [[nodiscard]] const SearchStats& search_stats() const noexcept { return stats_; }
  // Stops a hinted search makes before it sweeps blind (hint, ±1, ±2 ...; at most a revolution).
  [[nodiscard]] int hinted_stops(double sigma_rad) const;

 private:
  hal::Result<ControlStep> track(const vision::Detection& d, hal::TimePoint now);
  hal::Result<ControlStep> search(hal::TimePoint now);
  hal::Status command(std::int32_t goal, ControlStep& step);

  HeadServo& servo_;
  const MeasurementBuffer& encoder_;
  ControllerConfig config_;
  ControlMode mode_ = ControlMode::search;
  std::optional<hal::TimePoint> last_detection_;
  // alpha-beta state: unwrapped target bearing (steps) at filter_time_, rate in steps/s
  bool filter_init_ = false;
  double theta_ = 0, omega_ = 0;
  hal::TimePoint filter_time_{};
  std::optional<std::int32_t> last_goal_;
  // search state
  bool search_slewing_ = false;
  std::optional<hal::TimePoint> settled_at_;
  std::int32_t search_goal_ = 0;
  int search_dir_ = 1;              // +1 counter-clockwise; a fallback after a hint may go -1
  std::optional<SearchHint> hint_;  // for the next search
  double hint_centre_ = 0;          // steps, the running hinted search's centre
  int hint_stops_ = 0;              // its number of stops
  int hint_stop_ = -1;              // index of the current hinted stop; -1: blind
  SearchStats stats_;
};

// LiDAR readings taken while the head is still turning hit the background beside the
// landmark: the thesis's positive outliers (§5.1.2). A reading at t is valid only when the
// encoder's rate over the preceding window is below the limit.
struct SlewGate {
  // 0.2 rad/s: above tracking a 0.15 m/s robot crossing at 1 m (0.15 rad/s), far below a
  // search slew (the XL430 turns at several rad/s)
  double max_rate_steps_per_s = 130.0;
  Duration window = std::chrono::milliseconds(30);
  [[nodiscard]] bool head_still(const MeasurementBuffer& encoder, hal::TimePoint t) const;
};

}  // namespace swarmloc::control
