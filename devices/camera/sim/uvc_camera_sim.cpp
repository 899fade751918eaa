#include "swarmloc/camera/sim/uvc_camera_sim.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

namespace swarmloc::camera::sim {

namespace {

std::vector<hal::VideoMode> uyvy_30fps(std::uint32_t width, std::uint32_t height) {
  hal::VideoMode m;
  m.format = hal::PixelFormat::uyvy;  // the See3CAM_130's uncompressed format
  m.width = width;
  m.height = height;
  m.intervals = {{1, 30}};
  return {m};
}

}  // namespace

UvcCameraSim::UvcCameraSim(hal::Clock& clock, std::uint32_t width, std::uint32_t height,
                           hal::mock::FrameGenerator generator, Timing timing, std::uint64_t seed,
                           std::string name)
    : timing_(timing),
      exposure_ms_(timing.exposure_ms),
      seed_(seed),
      mock_(clock, uyvy_30fps(width, height), std::move(generator), std::move(name),
            hal::mock::FrameTiming{0, [this](std::int64_t k) { return stamp_delay(k); },
                                   hal::TimestampSource::start_of_exposure}) {
  // Frame 0's mid-exposure is at STREAMON; the stamp is its first payload's arrival, while
  // uvcvideo claims the start of exposure for every queue (uvc_queue_init).
  (void)mock_.set_control(hal::VideoControl::exposure_absolute,
                          static_cast<std::int32_t>(std::lround(timing.exposure_ms * 10)));
}

hal::Duration UvcCameraSim::stamp_delay(std::int64_t index) const {
  // Drawn from the frame's index, not in delivery order: a frame's stamp is the same whenever
  // (and whether) the host asks for it.
  std::mt19937_64 g(seed_ ^ (static_cast<std::uint64_t>(index) * 0x9e3779b97f4a7c15ULL));
  const double jitter = timing_.latency_jitter_ms > 0
                            ? std::normal_distribution<double>(0.0, timing_.latency_jitter_ms)(g)
                            : 0.0;
  const double ms = exposure_ms_ / 2 + std::max(0.0, timing_.latency_ms + jitter);
  return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double, std::milli>(ms));
}

hal::Status UvcCameraSim::set_control(hal::VideoControl control, std::int32_t value) {
  const bool exposure = control == hal::VideoControl::exposure_absolute;
  if (exposure && value < 1 && !mock_.disconnected())  // V4L2_CID_EXPOSURE_ABSOLUTE: 100 µs units
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           describe() + ": exposure below 100 us");
  SWARMLOC_TRY(mock_.set_control(control, value));
  if (exposure) exposure_ms_ = value / 10.0;
  return {};
}

}  // namespace swarmloc::camera::sim
