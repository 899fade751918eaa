// The real device backends behind a unit.yaml's endpoints, chosen at run time from the
// config:
//
//   servo.endpoint  serial:/dev/swarmloc/dxl?baud=1000000[&latency_ms=1]  termios -> dxl::Bus ->
//   Xl430 lidar.endpoint  i2c:/dev/i2c-1                    i2c-dev  -> LidarLiteV3 (+
//   lidar.power_en GPIO)
//                   mcp2221:[SERIAL]                  MCP2221 over hidraw -> LidarLiteV3
//   camera.endpoint v4l2:/dev/video0                  V4L2 -> camera::CameraSession (mode choice,
//                                                      exposure/white-balance lock, reopen after
//                                                      unplug)
//
// Every open failure names the config file, the key and the device:
//   "unit.yaml: camera.endpoint: v4l2:/dev/video99: not_found: ...".
// The openers are a seam: tests put a pty (servo), a mock I2C bus or a mock camera underneath.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "swarmloc/camera/camera_session.hpp"
#include "swarmloc/dynamixel/bus.hpp"
#include "swarmloc/dynamixel/xl430.hpp"
#include "swarmloc/hal/byte_stream.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/gpio.hpp"
#include "swarmloc/hal/i2c.hpp"
#include "swarmloc/hal/video.hpp"
#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"
#include "swarmloc/runtime/config.hpp"
#include "swarmloc/runtime/unit_runtime.hpp"

namespace swarmloc::runtime {

// What a serial endpoint's parameters mean (parsed and checked by serial_settings).
struct SerialSettings {
  std::uint32_t baud = 57600;          // XL430 factory default; the thesis units run 1 Mbaud
  std::optional<int> ftdi_latency_ms;  // U2D2: 1 ms (the ftdi_sio default of 16 ms costs a period)
};
// serial endpoint -> settings; errors name `what` (e.g. "unit.yaml: servo.endpoint").
hal::Result<SerialSettings> serial_settings(const Endpoint& e, std::string_view what);

// All endpoints sim: -> true; all real -> false; a mix is an error naming the first key that
// differs from servo.endpoint (`camera latency`: the simulated devices share one world).
// `swarmloc unit` uses simulation_of below, which allows sim: devices beside real ones.
hal::Result<bool> all_simulated(const UnitConfig& config);

// How `swarmloc unit` simulates a unit's devices (docs/runtime.md "Simulated devices"):
//   none   every endpoint is real;
//   world  all three sim: and sim.scenario set: that world's twins of the unit, which share it
//          (the world's camera and LiDAR look where the world's servo points);
//   bench  sim: without sim.scenario, for any of the three: each such device stands alone
//          before a fixed landmark (harness/bench.hpp), beside the real others.
// A real endpoint beside sim.scenario is an error naming the key and saying why: a world's
// simulated camera and LiDAR cannot follow a real servo, nor the world's servo a real camera.
enum class Simulation : std::uint8_t { none, world, bench };
hal::Result<Simulation> simulation_of(const UnitConfig& config);

// The backends, each replaceable. Defaults: open_serial_port, open_i2c_dev, hidapi + open_mcp2221,
// open_gpio_line, V4l2VideoSource::open.
struct HardwareOpeners {
  std::function<hal::Result<std::unique_ptr<hal::ByteStream>>(const std::string& path,
                                                              const SerialSettings&)>
      serial;
  std::function<hal::Result<std::unique_ptr<hal::I2cBus>>(const std::string& path)> i2c;
  std::function<hal::Result<std::unique_ptr<hal::I2cBus>>(const std::string& serial,
                                                          hal::Clock& clock)>
      mcp2221;
  std::function<hal::Result<std::unique_ptr<hal::GpioLine>>(const GpioLineConfig& line)> gpio;
  std::function<hal::Result<std::unique_ptr<hal::VideoSource>>(const std::string& path)> video;
  static HardwareOpeners linux_defaults();
};

// A CameraSession as the runtime's VideoSource: start() opens (mode nearest width x height,
// uncompressed only since the detector samples UYVY/YUYV in place; exposure locked to
// camera.exposure_ms), next_frame() reopens after an unplug. Timestamps stay at the start of
// exposure: the runtime itself adds exposure/2 (§3.3.1), so the session must not.
class SessionVideoSource final : public hal::VideoSource {
 public:
  SessionVideoSource(camera::VideoFactory factory, const UnitConfig& config, hal::Clock& clock);
  hal::Result<std::vector<hal::VideoMode>> modes() override;
  hal::Status start(const hal::VideoConfig& config) override;
  hal::Result<hal::FrameView> next_frame(hal::TimePoint deadline) override;
  void stop() override;
  hal::Status set_control(hal::VideoControl control, std::int32_t value) override;
  hal::Result<std::int32_t> get_control(hal::VideoControl control) override;
  [[nodiscard]] hal::VideoStats stats() const override { return session_.stats(); }
  [[nodiscard]] std::string describe() const override { return describe_; }
  [[nodiscard]] const camera::CameraSession& session() const { return session_; }

 private:
  camera::VideoFactory factory_;
  camera::SessionConfig session_config_;
  camera::CameraSession session_;
  std::string describe_;
};

// The unit's real devices, opened and built from the config's endpoints. Opening does not
// command anything (UnitRuntime::configure() pings and initializes).
class HardwareDevices {
 public:
  // The real devices among the endpoints; a sim: endpoint's device is left out (null in
  // devices(), for the caller's simulated one). Stops at the first that fails.
  static hal::Result<std::unique_ptr<HardwareDevices>> open(
      const UnitConfig& config, hal::Clock& clock,
      const HardwareOpeners& openers = HardwareOpeners::linux_defaults());
  // Each real device on its own, so that `unit --check` names every failure, not only the
  // first: a device that failed is null in devices() and its error is kept.
  struct Opened;
  static Opened open_each(const UnitConfig& config, hal::Clock& clock,
                          const HardwareOpeners& openers = HardwareOpeners::linux_defaults());
  [[nodiscard]] UnitDevices devices() { return {servo_.get(), lidar_.get(), camera_.get()}; }
  [[nodiscard]] dxl::Xl430& servo() { return *servo_; }
  [[nodiscard]] lidar::LidarLiteV3& lidar() { return *lidar_; }
  [[nodiscard]] SessionVideoSource& camera() { return *camera_; }

 private:
  HardwareDevices() = default;
  // open()'s steps, in this order; src names the config in errors.
  hal::Status open_servo(const UnitConfig& c, const std::string& src, hal::Clock& clock,
                         const HardwareOpeners& openers);
  hal::Status open_lidar(const UnitConfig& c, const std::string& src, hal::Clock& clock,
                         const HardwareOpeners& openers);
  hal::Status open_camera(const UnitConfig& c, const std::string& src, hal::Clock& clock,
                          const HardwareOpeners& openers);
  std::unique_ptr<hal::ByteStream> serial_;
  std::unique_ptr<dxl::Bus> bus_;
  std::unique_ptr<dxl::Xl430> servo_;
  std::unique_ptr<hal::I2cBus> i2c_;
  std::unique_ptr<hal::GpioLine> power_en_;
  std::unique_ptr<lidar::LidarLiteV3> lidar_;
  std::unique_ptr<SessionVideoSource> camera_;
};

struct HardwareDevices::Opened {
  std::unique_ptr<HardwareDevices> devices;
  std::optional<hal::Error> servo, lidar, camera;  // why each failed (none: opened or sim:)
};

}  // namespace swarmloc::runtime
