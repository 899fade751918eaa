// Servo controller (thesis §3.3.3) against a simulated head: a velocity-limited position servo,
// a camera that sees a landmark at a world bearing through the same pinhole model, and a
// detector that reports each image's landmark column after a processing delay.
#include <catch2/catch.hpp>
#include <cmath>
#include <deque>
#include <numbers>
#include <vector>

#include "swarmloc/control/servo_controller.hpp"

using namespace swarmloc;
using namespace swarmloc::control;
using namespace std::chrono_literals;

namespace {

constexpr double kStepsPerRad = 4096 / (2 * std::numbers::pi);

double wrap_half(double d) {
  d = std::fmod(d + 2048.0, 4096.0);
  if (d < 0) d += 4096.0;
  return d - 2048.0;
}

// Position-mode servo: moves towards the goal at a limited speed, in absolute steps 0..4095
// (like the XL430, it does not take the short way across 4095 -> 0).
class SimServo final : public HeadServo {
 public:
  explicit SimServo(double start, double speed_steps_per_s = 1500)
      : pos_(start), goal_(start), speed_(speed_steps_per_s) {}
  hal::Result<std::int32_t> present_position_steps() override {
    return static_cast<std::int32_t>(std::lround(pos_));
  }
  hal::Status set_goal_position_steps(std::int32_t steps) override {
    if (steps < 0 || steps > 4095)
      return hal::make_error(hal::ErrorKind::invalid_argument, "goal out of range");
    goal_ = steps;
    goals.push_back(steps);
    ++commands;
    return {};
  }
  void step(double dt_s) {
    const double d = goal_ - pos_, max = speed_ * dt_s;
    pos_ += std::clamp(d, -max, max);
  }
  double pos_, goal_, speed_;
  int commands = 0;
  std::vector<std::int32_t> goals;  // every goal sent, in order
};

struct Harness {
  hal::ManualClock clock{hal::TimePoint{10s}};
  SimServo servo;
  MeasurementBuffer encoder{BufferConfig{2s, 50ms, 1ms, 4096.0}};
  ControllerConfig cfg;
  ServoController ctl;
  double target_steps;           // world bearing of the landmark, in servo steps
  double target_rate = 0;        // steps per second
  hal::Duration latency = 40ms;  // detector processing time
  int converge_frames = 3;       // frames the landmark must be in view before it is detected
  int frames_in_view = 0;
  struct Pending {
    vision::Detection d;
    hal::TimePoint ready;
  };
  std::deque<Pending> pending;
  std::vector<double> errors;  // |head - target| at each frame, steps

  Harness(double head, double target, ControllerConfig c = make_config())
      : servo(head), cfg(c), ctl(servo, encoder, c), target_steps(target) {}

  static ControllerConfig make_config() {
    ControllerConfig c;
    c.centre_column_px = 1003.0;  // calibrated p_c off the image centre
    return c;
  }

  double focal() const { return (cfg.image_width / 2.0) / std::tan(cfg.hfov_rad / 2.0); }

  // The inverse of column_to_bearing_rad: where the landmark appears for a relative bearing.
  std::optional<double> column_for(double rel_rad) const {
    const double c = (cfg.image_width - 1) / 2.0;
    const double a = std::atan((cfg.centre_column_px - c) / focal()) - rel_rad;
    if (std::abs(a) > cfg.hfov_rad / 2 * 0.95) return std::nullopt;
    return c + focal() * std::tan(a);
  }

  void run_for(hal::Duration total) {
    const auto end = clock.now() + total;
    auto next_frame = clock.now();
    while (clock.now() < end) {
      servo.step(0.01);
      target_steps += target_rate * 0.01;
      REQUIRE(sample_encoder(servo, encoder, clock).ok());
      if (clock.now() >= next_frame) {  // a frame at 30 fps
        next_frame += 33333us;
        const double rel = wrap_half(target_steps - servo.pos_) / kStepsPerRad;
        errors.push_back(std::abs(wrap_half(target_steps - servo.pos_)));
        vision::Detection d;
        d.timestamp = clock.now();
        if (auto p = column_for(rel)) {
          ++frames_in_view;
          d.detected = frames_in_view >= converge_frames;
          d.x = *p;
        } else {
          frames_in_view = 0;
        }
        pending.push_back({d, clock.now() + latency});
      }
      while (!pending.empty() && pending.front().ready <= clock.now()) {
        auto r = ctl.update(pending.front().d, clock.now());
        REQUIRE(r.ok());
        pending.pop_front();
      }
      clock.advance(10ms);
    }
  }
  double head_error() const { return std::abs(wrap_half(target_steps - servo.pos_)); }
  double mean_recent_error(std::size_t n) const {
    double s = 0;
    for (std::size_t i = errors.size() - n; i < errors.size(); ++i) s += errors[i];
    return s / static_cast<double>(n);
  }
};

}  // namespace

TEST_CASE("pixel to bearing: p_c is zero, right of it is clockwise (negative)") {
  Harness h(2048, 2048);
  CHECK(h.ctl.column_to_bearing_rad(1003.0) == Approx(0.0).margin(1e-12));
  CHECK(h.ctl.column_to_bearing_rad(1200.0) < 0);
  // small angles agree with the thesis's (p - p_c)·F/R
  const double thesis = (1013.0 - 1003.0) * h.cfg.hfov_rad / h.cfg.image_width;
  CHECK(-h.ctl.column_to_bearing_rad(1013.0) == Approx(thesis).epsilon(0.15));
  // and the harness camera is the exact inverse
  CHECK(*h.column_for(h.ctl.column_to_bearing_rad(1500.0)) == Approx(1500.0));
}

TEST_CASE("track converges on a stationary target through the simulated servo") {
  Harness h(2048, 2048 + 0.2 * kStepsPerRad);  // 11.5 deg to the left, in view
  h.run_for(2s);
  CHECK(h.ctl.mode() == ControlMode::track);
  CHECK(h.head_error() <= 2.0);
  CHECK(h.servo.commands < 40);  // the deadband stops it chattering once centred
}

TEST_CASE("search finds a target behind the unit and then tracks it") {
  Harness h(1000, 1000 + 2048);  // directly behind
  REQUIRE_FALSE(h.column_for(wrap_half(h.target_steps - h.servo.pos_) / kStepsPerRad));
  h.run_for(1s);
  CHECK(h.ctl.mode() == ControlMode::search);
  const int n = h.ctl.search_steps_per_revolution();
  CHECK(n == 8);  // 48.2 deg steps cover 360 deg
  // at most a revolution of step + settle + dwell
  h.run_for(n * 1200ms);
  CHECK(h.ctl.mode() == ControlMode::track);
  h.run_for(1500ms);
  CHECK(h.head_error() <= 2.0);
}

TEST_CASE("the predictor keeps a moving landmark centred better than the thesis controller") {
  const double rate = 0.1 * kStepsPerRad;  // 0.1 rad/s: 0.15 m/s crossing at 1.5 m
  auto run = [&](bool predict) {
    ControllerConfig c = Harness::make_config();
    c.predict = predict;
    Harness h(2048, 2048, c);
    h.target_rate = rate;
    h.run_for(6s);
    CHECK(h.ctl.mode() == ControlMode::track);
    return h.mean_recent_error(60);
  };
  const double with = run(true), without = run(false);
  CAPTURE(with, without);
  CHECK(with < 0.6 * without);
  CHECK(with < 3.0);  // steps: < 0.27 deg behind a target turning at 5.7 deg/s
}

TEST_CASE("a short loss holds the goal, a long one starts the search") {
  Harness h(2048, 2048 + 100);
  h.run_for(1s);
  REQUIRE(h.ctl.mode() == ControlMode::track);
  vision::Detection lost;
  lost.timestamp = h.clock.now();
  auto r = h.ctl.update(lost, h.clock.now() + 100ms);
  REQUIRE(r.ok());
  CHECK(r->mode == ControlMode::track);
  CHECK_FALSE(r->goal_steps);
  r = h.ctl.update(lost, h.clock.now() + 900ms);
  REQUIRE(r.ok());
  CHECK(r->mode == ControlMode::search);
}

TEST_CASE("tracking without an encoder reading at the image time is an explicit error") {
  Harness h(2048, 2048);
  vision::Detection d;
  d.detected = true;
  d.x = 1100;
  d.timestamp = h.clock.now();
  auto r = h.ctl.update(d, h.clock.now());
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::not_found);
  CHECK_THAT(r.error().message, Catch::Contains("empty"));
  REQUIRE(sample_encoder(h.servo, h.encoder, h.clock).ok());
  d.timestamp = h.clock.now() + 500ms;
  CHECK_THAT(h.ctl.update(d, h.clock.now()).error().message, Catch::Contains("future"));
}

TEST_CASE("the slew gate marks readings taken while the head turns as invalid") {
  Harness h(1000, 1000 + 2048);  // nothing in view: the controller searches
  SlewGate gate;
  int moving = 0, still = 0;
  bool was_slewing = false;
  for (int i = 0; i < 300; ++i) {  // 3 s: at least two search steps
    h.run_for(10ms);
    const bool slewing_now = std::abs(h.servo.goal_ - h.servo.pos_) > 5;
    const bool slewing = slewing_now && was_slewing;  // moving through the whole gate window
    was_slewing = slewing_now;
    const bool ok = gate.head_still(h.encoder, h.clock.now() - 10ms);
    if (slewing && h.encoder.size() > 10) {
      ++moving;
      CHECK_FALSE(ok);
    }
    if (!slewing && [&] {
          auto l = h.encoder.rate_at(h.clock.now() - 10ms, 50ms);
          return l.ok() && std::abs(l.value()) < 1;
        }()) {
      ++still;
      CHECK(ok);
    }
  }
  CHECK(moving > 3);
  CHECK(still > 50);
}

TEST_CASE("controller configuration is validated") {
  ControllerConfig c;
  CHECK(c.validate().ok());
  c.centre_column_px = 5000;
  CHECK_THAT(c.validate().error().message, Catch::Contains("centre_column_px"));
  c = {};
  c.search_step_rad = 2.0;
  CHECK_THAT(c.validate().error().message, Catch::Contains("blind"));
  c = {};
  c.alpha = 0;
  CHECK_FALSE(c.validate().ok());
}

// ---- pointing hint (the moving swarm: the base knows roughly where the target is) ----------

namespace {

// Time until the controller tracks the target, or nullopt within `limit`.
std::optional<hal::Duration> time_to_track(Harness& h, hal::Duration limit) {
  const auto t0 = h.clock.now();
  while (h.clock.now() - t0 < limit) {
    h.run_for(50ms);
    if (h.ctl.mode() == ControlMode::track) return h.clock.now() - t0;
  }
  return std::nullopt;
}

}  // namespace

TEST_CASE(
    "pointing hint: the search goes straight to the hinted bearing and finds the target there") {
  Harness h(1000, 1000 + 2048);  // directly behind: the blind sweep's worst case
  h.ctl.set_search_hint(SearchHint{1000 + 2048 + 30, 0.05});  // 2.6 deg off, well inside the view
  const auto hinted = time_to_track(h, 10s);
  REQUIRE(hinted);
  REQUIRE_FALSE(h.servo.goals.empty());
  CHECK(h.servo.goals.front() == 1000 + 2048 + 30);  // the first command is the hint itself
  CHECK(h.ctl.search_stats().searches == 1);
  CHECK(h.ctl.search_stats().hinted == 1);
  CHECK(h.ctl.search_stats().found_at_hint == 1);
  CHECK(h.ctl.search_stats().hint_exhausted == 0);
  h.run_for(1500ms);
  CHECK(h.head_error() <= 2.0);

  Harness blind(1000, 1000 + 2048);
  const auto without = time_to_track(blind, 15s);
  REQUIRE(without);
  CHECK(blind.ctl.search_stats().hinted == 0);
  CAPTURE(hinted->count(), without->count());
  CHECK(*hinted < *without / 2);  // one slew instead of four stops with their dwells
}

TEST_CASE(
    "pointing hint: unseen at the hint, the search tries +-1, +-2 steps around it, then sweeps "
    "blind") {
  Harness h(2048, 0);
  h.converge_frames = 1 << 30;  // the detector never fires: watch the whole plan
  const double c = 1000, sigma = 0.5;
  const double s = h.cfg.search_step_rad * kStepsPerRad;  // 548 steps
  REQUIRE(h.ctl.hinted_stops(sigma) == 5);                // 3σ = 1.5 rad: ±2 steps
  h.ctl.set_search_hint(SearchHint{c, sigma});
  h.run_for(14s);
  const std::vector<double> offsets{0, 1, -1, 2, -2, /* blind, outward from -2: */ -3, -4, -5};
  REQUIRE(h.servo.goals.size() >= offsets.size());
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    INFO("stop " << i);
    CHECK(std::abs(wrap_half(h.servo.goals[i] - (c + offsets[i] * s))) <= 1.0);
  }
  CHECK(h.ctl.search_stats().hinted == 1);
  CHECK(h.ctl.search_stats().found_at_hint == 0);
  CHECK(h.ctl.search_stats().hint_exhausted == 1);
  // After the hinted region the sweep goes on round the full circle, one step at a time.
  for (std::size_t i = offsets.size(); i < h.servo.goals.size(); ++i)
    CHECK(std::abs(std::abs(wrap_half(h.servo.goals[i] - h.servo.goals[i - 1])) - s) <= 1.0);
}

TEST_CASE(
    "pointing hint: a wrong hint still finds the target within the hinted stops plus one "
    "revolution") {
  // The target is opposite the hint: the hinted region (±1 step for σ = 0.1) is searched in
  // vain, then the blind sweep from there covers the circle: never lost for good.
  // (Target at the 0/4095 endpoint, which the position-mode head does not slew across.)
  Harness far(2048, 0);  // target 180 deg from the head and from the hint
  const int n = far.ctl.search_steps_per_revolution();
  far.ctl.set_search_hint(SearchHint{2048, 0.1});
  const auto t = time_to_track(far, (3 + n) * 1500ms);
  REQUIRE(t);
  CHECK(far.ctl.search_stats().hint_exhausted == 1);
  CHECK(far.ctl.search_stats().found_at_hint == 0);
}

TEST_CASE("pointing hint: even a hinted bearing already in the image is slewed onto and centred") {
  // Measured in the 20-unit swarm: looking from where the head stood when the hint was within
  // 15 deg found fewer targets at the first stop (34 of 45 against 39 of 47): a target near
  // the image edge is detected less reliably than one on the axis.
  Harness h(2048, 0);
  h.converge_frames = 1 << 30;
  h.ctl.set_search_hint(SearchHint{2048 + 150, 0.05});
  h.run_for(300ms);
  CHECK(h.ctl.search_stats().hinted == 1);
  REQUIRE(h.servo.goals.size() == 1);
  CHECK(h.servo.goals.front() == 2048 + 150);
}

TEST_CASE(
    "pointing hint: a vague hint's alternating sweep is capped at one revolution, no hint changes "
    "nothing") {
  Harness h(2048, 2048);
  const int n = h.ctl.search_steps_per_revolution();
  CHECK(h.ctl.hinted_stops(0.01) == 3);  // the hint and one step either side at least
  CHECK(h.ctl.hinted_stops(1.0) == n);
  CHECK(h.ctl.hinted_stops(3.0) == n);
  // A hint handed to a search in progress starts it over at the hint.
  Harness s(1000, 1000 + 2048);
  s.converge_frames = 1 << 30;
  s.run_for(2s);  // blind: dwelt at 1000, stepped on
  REQUIRE(s.ctl.mode() == ControlMode::search);
  const auto sent = s.servo.goals.size();
  s.ctl.set_search_hint(SearchHint{3500, 0.05});
  s.run_for(200ms);
  REQUIRE(s.servo.goals.size() == sent + 1);
  CHECK(s.servo.goals.back() == 3500);
  CHECK(s.ctl.search_stats().searches == 2);
  // nullopt leaves the search alone.
  s.ctl.set_search_hint(std::nullopt);
  s.run_for(100ms);
  CHECK(s.servo.goals.back() == 3500);
  CHECK(s.ctl.search_stats().hinted == 1);
}

TEST_CASE("pointing hint: a hint ends the track hold on the previous target at once") {
  Harness h(2048, 2048 + 100);
  h.run_for(1s);
  REQUIRE(h.ctl.mode() == ControlMode::track);
  vision::Detection lost;
  lost.timestamp = h.clock.now();
  h.ctl.set_search_hint(SearchHint{3000, 0.05});      // the next visit's target, elsewhere
  auto r = h.ctl.update(lost, h.clock.now() + 50ms);  // within lost_timeout
  REQUIRE(r.ok());
  CHECK(r->mode == ControlMode::search);
  REQUIRE(r->goal_steps);
  CHECK(*r->goal_steps == 3000);
}

TEST_CASE(
    "pointing hint: a target found without searching spends the hint, a later loss searches "
    "blind") {
  Harness h(2048, 2048 + 100);
  h.run_for(1s);
  REQUIRE(h.ctl.mode() == ControlMode::track);
  // The next visit is to the same target, still in view (a unit with one target): the
  // detections go on, the hint is never used.
  h.ctl.set_search_hint(SearchHint{3500, 0.05});
  h.run_for(500ms);
  REQUIRE(h.ctl.mode() == ControlMode::track);
  h.target_steps += 2048;  // it vanishes behind the unit
  h.run_for(1500ms);
  REQUIRE(h.ctl.mode() == ControlMode::search);
  CHECK(h.ctl.search_stats().hinted == 0);
  for (const auto g : h.servo.goals) CHECK(g != 3500);
}
