// Closed loop on synthetic frames: the renderer draws the landmark where the simulated head
// would see it, the particle detector finds it, the controller turns the head (thesis §3.3).
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "swarmloc/control/servo_controller.hpp"
#include "swarmloc/vision/particle_detector.hpp"
#include "swarmloc/vision/render.hpp"

using namespace swarmloc;
using namespace swarmloc::control;
using namespace std::chrono_literals;

namespace {
class SlewServo final : public HeadServo {
 public:
  explicit SlewServo(double p) : pos(p), goal(p) {}
  hal::Result<std::int32_t> present_position_steps() override {
    return static_cast<std::int32_t>(std::lround(pos));
  }
  hal::Status set_goal_position_steps(std::int32_t s) override { return goal = s, hal::Status{}; }
  void step(double dt) { pos += std::clamp(goal - pos, -1500 * dt, 1500 * dt); }
  double pos, goal;
};
}  // namespace

TEST_CASE("closed loop: rendered frames -> particle detector -> controller centres the landmark") {
  constexpr int kW = 960, kH = 540;  // half resolution keeps the test fast; same 60.2 deg FOV
  const double steps_per_rad = 4096 / (2 * std::numbers::pi);
  hal::ManualClock clock;
  SlewServo servo(2048);
  MeasurementBuffer encoder(BufferConfig{2s, 50ms, 1ms, 4096.0});
  ControllerConfig cfg;
  cfg.image_width = kW;
  cfg.centre_column_px = 470.0;
  ServoController ctl(servo, encoder, cfg);
  vision::ParticleDetector det(vision::ParticleDetectorConfig{});
  const double focal = (kW / 2.0) / std::tan(cfg.hfov_rad / 2);
  const double target = 2048 - 0.3 * steps_per_rad;  // 17 deg to the right
  const vision::PixelSize size = vision::landmark_size_px(3.0, cfg.hfov_rad, kW);

  vision::Scene scene;
  scene.width = kW;
  scene.height = kH;
  scene.noise_sigma = 5;
  std::vector<std::uint8_t> buf(vision::frame_bytes(scene, vision::PixelFormat::uyvy));
  auto next_frame = clock.now();
  double last_x = 0;
  for (int tick = 0; tick < 200; ++tick) {  // 2 s at 100 Hz
    servo.step(0.01);
    REQUIRE(sample_encoder(servo, encoder, clock).ok());
    if (clock.now() >= next_frame) {
      next_frame += 33333us;
      const double rel = (target - servo.pos) / steps_per_rad;
      const double a = std::atan((cfg.centre_column_px - (kW - 1) / 2.0) / focal) - rel;
      scene.landmark.reset();
      if (std::abs(a) < cfg.hfov_rad / 2) {
        vision::RenderedLandmark l;
        l.cx = (kW - 1) / 2.0 + focal * std::tan(a);
        l.cy = kH / 2.0;
        l.width_px = size.width_px;
        l.height_px = size.height_px;
        scene.landmark = l;
      }
      scene.seed = static_cast<std::uint64_t>(tick + 1);
      auto view = vision::render_scene(scene, vision::PixelFormat::uyvy, buf);
      REQUIRE(view.ok());
      auto d = det.detect(*view, clock.now());
      REQUIRE(d.ok());
      if (d->detected) last_x = d->x;
      REQUIRE(ctl.update(*d, clock.now()).ok());
    }
    clock.advance(10ms);
  }
  CHECK(ctl.mode() == ControlMode::track);
  CHECK(std::abs(servo.pos - target) <= 3.0);            // steps: 0.26 deg
  CHECK(std::abs(last_x - cfg.centre_column_px) < 3.0);  // the landmark sits on p_c
}
