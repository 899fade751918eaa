#include "swarmloc/control/servo_controller.hpp"

#include <cmath>
#include <numbers>
#include <string>

namespace swarmloc::control {

namespace {
constexpr double kStepsPerRad = kStepsPerRev / (2 * std::numbers::pi);

double wrap_steps_half(double d) {  // into [-2048, 2048)
  d = std::fmod(d + kStepsPerRev / 2.0, kStepsPerRev);
  if (d < 0) d += kStepsPerRev;
  return d - kStepsPerRev / 2.0;
}
std::int32_t wrap_goal(double steps) {
  auto s = static_cast<std::int32_t>(std::lround(steps)) % kStepsPerRev;
  return s < 0 ? s + kStepsPerRev : s;
}
hal::Error bad(const std::string& what) {
  return hal::make_error(hal::ErrorKind::invalid_argument, "servo controller: " + what);
}
}  // namespace

hal::Status sample_encoder(HeadServo& servo, MeasurementBuffer& encoder, const hal::Clock& clock) {
  SWARMLOC_TRY_ASSIGN(const auto pos, servo.present_position_steps());
  return encoder.push(clock.now(), pos);
}

std::string_view to_string(ControlMode m) noexcept {
  return m == ControlMode::track ? "track" : "search";
}

hal::Status ControllerConfig::validate() const {
  if (image_width < 2) return bad("image_width must be >= 2");
  if (!(hfov_rad > 0 && hfov_rad < std::numbers::pi)) return bad("hfov_rad must be in (0, pi)");
  if (!(centre_column_px >= 0 && centre_column_px <= image_width - 1))
    return bad("centre_column_px " + std::to_string(centre_column_px) + " is outside the image");
  if (image_x_to_steps_sign != 1 && image_x_to_steps_sign != -1)
    return bad("image_x_to_steps_sign must be +1 or -1");
  if (!(search_step_rad > 0 && search_step_rad <= hfov_rad))
    return bad("search_step_rad must be in (0, hfov]: a larger step leaves blind sectors");
  if (dwell < Duration::zero() || lost_timeout < Duration::zero() ||
      command_latency < Duration::zero())
    return bad("dwell, lost_timeout and command_latency must be >= 0");
  if (!(alpha > 0 && alpha <= 1) || !(beta >= 0 && beta < 2))
    return bad("predictor gains must satisfy 0 < alpha <= 1, 0 <= beta < 2");
  if (!(hint_sigmas > 0 && std::isfinite(hint_sigmas)))
    return bad("hint_sigmas must be > 0 (the hinted region is +-hint_sigmas x sigma)");
  if (settle_tolerance_steps < 0 || deadband_steps < 0)
    return bad("settle_tolerance_steps and deadband_steps must be >= 0");
  return {};
}

ServoController::ServoController(HeadServo& servo, const MeasurementBuffer& encoder,
                                 ControllerConfig config)
    : servo_(servo), encoder_(encoder), config_(config) {}

double column_to_bearing_rad(const ControllerConfig& config, double p) {
  const double focal_px = (config.image_width / 2.0) / std::tan(config.hfov_rad / 2.0);
  const double c = (config.image_width - 1) / 2.0;  // optical axis (principal point)
  const double b =
      std::atan((p - c) / focal_px) - std::atan((config.centre_column_px - c) / focal_px);
  return -b;  // image x to the right = clockwise = negative bearing
}

double ServoController::column_to_bearing_rad(double p) const {
  return control::column_to_bearing_rad(config_, p);
}

int ServoController::search_steps_per_revolution() const {
  return static_cast<int>(std::ceil(2 * std::numbers::pi / config_.search_step_rad - 1e-9));
}

hal::Status ServoController::command(std::int32_t goal, ControlStep& step) {
  if (last_goal_ && std::abs(wrap_steps_half(goal - *last_goal_)) < config_.deadband_steps)
    return {};
  SWARMLOC_TRY(servo_.set_goal_position_steps(goal));
  last_goal_ = goal;
  step.goal_steps = goal;
  return {};
}

void ServoController::set_search_hint(std::optional<SearchHint> hint) {
  hint_ = hint;
  if (!hint) return;  // no hint: everything goes on as it would have
  // A hint comes with a new visit: the track hold and the predictor state belong to the
  // previous target, and a search in progress starts over at the hint.
  last_detection_.reset();
  filter_init_ = false;
  if (mode_ == ControlMode::search) {
    search_slewing_ = false;
    settled_at_.reset();
  }
}

int ServoController::hinted_stops(double sigma_rad) const {
  // Stops at 0, +1, -1, +2, -2 ... search steps cover +-k steps around the hint; k reaches
  // hint_sigmas·σ (a stop sees ±HFOV/2 around it, wider than the step). Never more stops
  // than a full revolution takes: with a vague hint the alternating sweep is the whole circle.
  const double k = std::ceil(config_.hint_sigmas * sigma_rad / config_.search_step_rad - 1e-9);
  const double stops = 2 * std::max(1.0, k) + 1;
  return static_cast<int>(std::min<double>(stops, search_steps_per_revolution()));
}

hal::Result<ControlStep> ServoController::update(const vision::Detection& d, hal::TimePoint now) {
  if (d.detected) {
    last_detection_ = d.timestamp;
    // Found without a search: the hint is spent. A later loss searches from where the
    // target was lost, not from where it was expected before.
    hint_.reset();
    if (mode_ != ControlMode::track) {
      if (hint_stop_ == 0) ++stats_.found_at_hint;  // seen at (or on the way to) the hinted stop
      hint_stop_ = -1;
      mode_ = ControlMode::track;
      filter_init_ = false;
    }
    return track(d, now);
  }
  if (mode_ == ControlMode::track && last_detection_ &&
      now - *last_detection_ < config_.lost_timeout) {
    ControlStep hold;  // a short loss (occlusion, blur): hold the last goal
    hold.mode = ControlMode::track;
    hold.target_steps = theta_;
    return hold;
  }
  if (mode_ != ControlMode::search) {
    mode_ = ControlMode::search;
    search_slewing_ = false;
    settled_at_.reset();
  }
  return search(now);
}

hal::Result<ControlStep> ServoController::track(const vision::Detection& d, hal::TimePoint now) {
  const Lookup enc = encoder_.at(d.timestamp);
  if (!enc)
    return hal::make_error(hal::ErrorKind::not_found,
                           "servo controller: no encoder position at the image time (" +
                               std::string(to_string(enc.reason())) + ")");
  ControlStep step;
  step.mode = ControlMode::track;
  step.error_rad = column_to_bearing_rad(d.x);
  const double z = enc.value() + step.error_rad * kStepsPerRad;  // target bearing at t_image

  if (!filter_init_) {
    theta_ = z;
    omega_ = 0;
    filter_time_ = d.timestamp;
    filter_init_ = true;
  } else {
    const double dt = std::chrono::duration<double>(d.timestamp - filter_time_).count();
    if (dt > 0) {
      const double predicted = theta_ + omega_ * dt;
      const double r = wrap_steps_half(z - predicted);
      theta_ = predicted + config_.alpha * r;
      omega_ += config_.beta * r / dt;
      filter_time_ = d.timestamp;
    }
  }
  step.target_steps = theta_;
  double goal = z;  // the thesis: encoder at image time + error
  if (config_.predict) {
    const double lead =
        std::chrono::duration<double>(now - filter_time_ + config_.command_latency).count();
    goal = theta_ + omega_ * lead;
  }
  SWARMLOC_TRY(command(wrap_goal(goal), step));
  return step;
}

hal::Result<ControlStep> ServoController::search(hal::TimePoint now) {
  ControlStep step;
  step.mode = ControlMode::search;
  if (encoder_.empty())
    return hal::make_error(hal::ErrorKind::not_found, "servo controller: no encoder reading yet");
  const double present = encoder_.newest().value;
  const double step_steps = config_.search_step_rad * kStepsPerRad;
  if (!search_slewing_ && !settled_at_) {  // entering search
    ++stats_.searches;
    search_dir_ = 1;
    if (hint_) {  // go to where the target should be first
      ++stats_.hinted;
      hint_centre_ = hint_->goal_steps;
      hint_stops_ = hinted_stops(hint_->sigma_rad);
      hint_stop_ = 0;
      hint_.reset();  // one hinted search per hint
      search_goal_ = wrap_goal(hint_centre_);
      if (std::abs(wrap_steps_half(present - search_goal_)) <= config_.settle_tolerance_steps) {
        settled_at_ = now;  // already there: dwell
        return step;
      }
      search_slewing_ = true;
      last_goal_.reset();
      SWARMLOC_TRY(command(search_goal_, step));
      return step;
    }
    hint_stop_ = -1;  // blind: dwell where we are first
    search_goal_ = wrap_goal(present);
    settled_at_ = now;
    return step;
  }
  if (search_slewing_) {
    if (std::abs(wrap_steps_half(present - search_goal_)) <= config_.settle_tolerance_steps) {
      search_slewing_ = false;
      settled_at_ = now;  // the dwell starts once the head stands still (no motion blur)
    }
    return step;
  }
  if (now - *settled_at_ >= config_.dwell) {
    if (hint_stop_ >= 0 && hint_stop_ + 1 < hint_stops_) {
      // Outward from the hint, alternately left and right: +1, -1, +2, -2 ... steps.
      ++hint_stop_;
      const int k = (hint_stop_ + 1) / 2;
      const int side = hint_stop_ % 2 == 1 ? 1 : -1;
      search_goal_ = wrap_goal(hint_centre_ + side * k * step_steps);
    } else {
      if (hint_stop_ >= 0) {
        // The hinted region is exhausted: the blind sweep goes on from the last stop, outward
        // (away from the hint), so the sectors not looked at yet come first; it then keeps
        // sweeping the full circle like a search that had no hint.
        ++stats_.hint_exhausted;
        search_dir_ = hint_stop_ % 2 == 1 ? 1 : -1;
        hint_stop_ = -1;
      }
      search_goal_ = wrap_goal(search_goal_ + search_dir_ * step_steps);
    }
    search_slewing_ = true;
    settled_at_.reset();
    last_goal_.reset();  // always send a search step
    SWARMLOC_TRY(command(search_goal_, step));
  }
  return step;
}

bool SlewGate::head_still(const MeasurementBuffer& encoder, hal::TimePoint t) const {
  const Lookup rate = encoder.rate_at(t, window);
  return rate.ok() && std::abs(rate.value()) <= max_rate_steps_per_s;
}

}  // namespace swarmloc::control
