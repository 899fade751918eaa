#include "swarmloc/harness/bench.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace swarmloc::harness {

namespace {

// The hue in the middle of [h_min, h_max], across 179 -> 0 when the range wraps.
int middle_hue(const vision::HsvRange& r) {
  const int lo = r.h_min, hi = r.h_max >= r.h_min ? r.h_max : r.h_max + 180;
  return ((lo + hi) / 2) % 180;
}

// `preferred` when the range holds it with `margin` to spare each side (render shading and
// pixel noise move S and V), else the range's middle.
int inside(int lo, int hi, int preferred, int margin) {
  return lo + margin <= preferred && preferred + margin <= hi ? preferred : (lo + hi) / 2;
}

sim::Hsv hsv_in(const vision::HsvRange& r) {
  return {middle_hue(r), inside(r.s_min, r.s_max, 230, 25), inside(r.v_min, r.v_max, 200, 40)};
}

}  // namespace

sim::LandmarkLook look_for(const vision::LandmarkColours& colours) {
  sim::LandmarkLook look;
  look.top = hsv_in(colours.upper);
  look.bottom = hsv_in(colours.lower);
  return look;
}

hal::Result<std::unique_ptr<BenchDevices>> BenchDevices::build(const std::string& unit,
                                                               const runtime::UnitConfig& config,
                                                               const std::string& landmark,
                                                               const sim::LandmarkLook& look,
                                                               hal::Clock& clock) {
  sim::Room room;
  room.x_min = -1000;
  room.x_max = 5000;
  room.y_min = -2000;
  room.y_max = 2000;
  sim::CameraModel camera;
  camera.width = config.camera_width;
  camera.height = config.camera_height;
  std::unique_ptr<BenchDevices> b(new BenchDevices(sim::World(room, camera)));
  sim::UnitSpec u;
  u.id = unit;
  u.noise.lidar = config.lidar_model_or_default();  // the twin answers as characterized
  u.noise.servo_zero_step = config.zero_step;
  SWARMLOC_TRY(b->world_.add_unit(u));
  sim::LandmarkSpec l;
  l.id = landmark;
  l.position = {kBenchRangeMm, 0.0};
  l.look = look;
  SWARMLOC_TRY(b->world_.add_landmark(l));
  if (config.servo_id < 0 || config.servo_id > 252)
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           fmt::format("servo.id: must be in 0..252, got {}", config.servo_id));
  b->devices_ = std::make_unique<SimUnitDevices>(b->world_, *b->world_.unit(unit),
                                                 config.exposure_ms, config.sim_seed, &clock,
                                                 static_cast<std::uint8_t>(config.servo_id));
  b->landmark_ = landmark;
  return b;
}

hal::Result<std::unique_ptr<BenchDevices>> BenchDevices::create(const runtime::UnitConfig& config,
                                                                hal::Clock& clock) {
  std::string landmark = kBenchLandmark;
  sim::LandmarkLook look;
  if (!config.targets.empty()) {
    const auto& t = config.targets.front();
    landmark = t.id;
    look = look_for(t.colours);  // given, or the detector's defaults the unit looks for
    look.radius_mm = t.radius_mm;
  }
  return build(config.unit.empty() ? std::string("unit") : config.unit, config, landmark, look,
               clock);
}

hal::Result<std::unique_ptr<BenchDevices>> BenchDevices::for_camera(
    const vision::LandmarkColours& colours, std::uint32_t width, std::uint32_t height,
    hal::Clock& clock) {
  runtime::UnitConfig config;
  config.camera_width = width;
  config.camera_height = height;
  return build("camera", config, kBenchLandmark, look_for(colours), clock);
}

std::string BenchDevices::describe() const {
  return fmt::format("bench: landmark {} at {:.0f} mm straight ahead", landmark_, kBenchRangeMm);
}

}  // namespace swarmloc::harness
