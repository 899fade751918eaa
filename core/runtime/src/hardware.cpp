#include "swarmloc/runtime/hardware.hpp"

#include <fmt/format.h>

#include <charconv>
#include <limits>

#include "swarmloc/hal/linux/gpio_line.hpp"
#include "swarmloc/hal/linux/i2c_dev.hpp"
#include "swarmloc/hal/linux/serial_port.hpp"
#include "swarmloc/hal/linux/usb_enum.hpp"
#include "swarmloc/hal/linux/v4l2_video.hpp"
#include "swarmloc/hal/mcp2221_i2c.hpp"

namespace swarmloc::runtime {

namespace {

using hal::ErrorKind;

std::string source_of(const UnitConfig& c) {
  return c.source.empty() ? std::string("unit config") : c.source.string();
}

hal::Error invalid(std::string_view what, const std::string& why) {
  return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: {}", what, why));
}

// The backend's error with the config key and the endpoint in front; the kind (not_found,
// busy, io/EACCES, disconnected) and errno are kept, so describe() still ends in strerror and
// the CLI's exit code still says what happened.
hal::Error open_failed(std::string_view what, const Endpoint& e, const hal::Error& err) {
  return err.with_context(fmt::format("{}: {}", what, e.str()));
}

hal::Status only_params(const Endpoint& e, std::string_view what,
                        std::initializer_list<std::string_view> allowed) {
  for (const auto& [k, v] : e.params) {
    bool ok = false;
    for (auto a : allowed) ok = ok || a == k;
    if (!ok) {
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      return invalid(what, fmt::format("'{}': unknown parameter '{}' (expected: {})", e.str(), k,
                                       list.empty() ? std::string("none") : list));
    }
  }
  return {};
}

hal::Result<long long> integer_param(const Endpoint& e, std::string_view what,
                                     const std::string& key, long long lo, long long hi) {
  const std::string& v = e.params.at(key);
  long long n = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
  if (ec != std::errc{} || end != v.data() + v.size() || v.empty())
    return invalid(what, fmt::format("'{}': {} must be an integer, got '{}'", e.str(), key, v));
  if (n < lo || n > hi)
    return invalid(what,
                   fmt::format("'{}': {} must be in {}..{}, got {}", e.str(), key, lo, hi, n));
  return n;
}

}  // namespace

hal::Result<SerialSettings> serial_settings(const Endpoint& e, std::string_view what) {
  SWARMLOC_TRY(only_params(e, what, {"baud", "latency_ms"}));
  SerialSettings s;
  if (e.params.count("baud")) {
    // XL430 baud rates run from 9600 to 4.5 Mbit/s (control table 8, codes 0..7).
    SWARMLOC_TRY_ASSIGN(const auto b, integer_param(e, what, "baud", 9600, 4'500'000));
    s.baud = static_cast<std::uint32_t>(b);
  }
  if (e.params.count("latency_ms")) {
    // 1..255 ms: the ftdi_sio latency_timer range
    SWARMLOC_TRY_ASSIGN(const auto l, integer_param(e, what, "latency_ms", 1, 255));
    s.ftdi_latency_ms = static_cast<int>(l);
  }
  return s;
}

hal::Result<bool> all_simulated(const UnitConfig& c) {
  const bool servo = c.servo_endpoint.scheme == EndpointScheme::sim;
  const std::string src = source_of(c);
  struct Key {
    const char* name;
    const Endpoint* e;
  };
  for (const Key k :
       {Key{"lidar.endpoint", &c.lidar_endpoint}, Key{"camera.endpoint", &c.camera_endpoint}})
    if ((k.e->scheme == EndpointScheme::sim) != servo)
      return hal::make_error(
          ErrorKind::invalid_argument,
          fmt::format("{}: {}: '{}' with servo.endpoint '{}': simulated and real devices cannot be "
                      "mixed (the simulated ones share one world); use sim: for all three or none",
                      src, k.name, k.e->str(), c.servo_endpoint.str()));
  return servo;
}

hal::Result<Simulation> simulation_of(const UnitConfig& c) {
  const Endpoint* endpoints[] = {&c.servo_endpoint, &c.lidar_endpoint, &c.camera_endpoint};
  const char* keys[] = {"servo.endpoint", "lidar.endpoint", "camera.endpoint"};
  int simulated = 0;
  for (const auto* e : endpoints) simulated += e->scheme == EndpointScheme::sim ? 1 : 0;
  if (simulated == 0) return Simulation::none;
  if (c.sim_scenario.empty()) return Simulation::bench;
  if (simulated == 3) return Simulation::world;
  for (int i = 0; i < 3; ++i)
    if (endpoints[i]->scheme != EndpointScheme::sim)
      return hal::make_error(
          ErrorKind::invalid_argument,
          fmt::format("{}: {}: '{}' with sim.scenario '{}': the devices of a simulated world "
                      "share it (its camera and LiDAR look where its servo points), so none "
                      "of them can be real; remove sim.scenario to run each sim: device alone "
                      "before a fixed landmark (docs/runtime.md \"Simulated devices\"), or use "
                      "sim: for all three",
                      source_of(c), keys[i], endpoints[i]->str(), c.sim_scenario));
  return Simulation::world;  // not reached: some endpoint is real
}

HardwareOpeners HardwareOpeners::linux_defaults() {
  HardwareOpeners o;
  o.serial = [](const std::string& path, const SerialSettings& s) {
    return hal::sys::open_serial_port(path, {s.baud, true, s.ftdi_latency_ms});
  };
  o.i2c = [](const std::string& path) { return hal::sys::open_i2c_dev(path); };
  o.mcp2221 = [](const std::string& serial_number,
                 hal::Clock& clock) -> hal::Result<std::unique_ptr<hal::I2cBus>> {
    SWARMLOC_TRY_ASSIGN(auto hid, hal::sys::make_hidapi_enumerator());
    SWARMLOC_TRY_ASSIGN(auto dev, hal::open_mcp2221(*hid, clock, serial_number));
    return std::unique_ptr<hal::I2cBus>(std::move(dev));
  };
  o.gpio = [](const GpioLineConfig& g) {
    const hal::sys::GpioStart start = g.start == GpioStartLevel::on ? hal::sys::GpioStart::active
                                      : g.start == GpioStartLevel::off
                                          ? hal::sys::GpioStart::inactive
                                          : hal::sys::GpioStart::as_is;
    return hal::sys::open_gpio_line(g.chip, g.line, "swarmloc lidar POWER_EN", g.active_low, start);
  };
  o.video = [](const std::string& path) -> hal::Result<std::unique_ptr<hal::VideoSource>> {
    SWARMLOC_TRY_ASSIGN(auto v, hal::sys::V4l2VideoSource::open(path));
    return std::unique_ptr<hal::VideoSource>(std::move(v));
  };
  return o;
}

// ---- SessionVideoSource ----

SessionVideoSource::SessionVideoSource(camera::VideoFactory factory, const UnitConfig& config,
                                       hal::Clock& clock)
    : factory_(factory),
      session_config_([&] {
        camera::SessionConfig sc;
        sc.mode.width = config.camera_width;
        sc.mode.height = config.camera_height;
        sc.mode.formats = {hal::PixelFormat::uyvy, hal::PixelFormat::yuyv};
        camera::ColourLock lock;
        lock.exposure_100us =
            static_cast<std::int32_t>(config.exposure_ms * 10.0 + 0.5);  // V4L2: 100 µs units
        sc.colour_lock = lock;
        sc.stamp_mid_exposure = false;  // the runtime moves the stamp itself (camera.latency_ms)
        sc.reopen_after_timeouts = config.camera_reopen_after_timeouts;
        return sc;
      }()),
      session_(std::move(factory), session_config_, clock),
      describe_(fmt::format("camera session ({}x{}, exposure {} ms)", config.camera_width,
                            config.camera_height, config.exposure_ms)) {}

hal::Result<std::vector<hal::VideoMode>> SessionVideoSource::modes() {
  if (session_.is_open()) return session_.modes();
  SWARMLOC_TRY_ASSIGN(const auto src, factory_());
  return src->modes();
}

hal::Status SessionVideoSource::start(const hal::VideoConfig&) {
  // The runtime's width/height are the session's mode request already; the session picks the
  // format and rate from what the device enumerates.
  return session_.open();
}

hal::Result<hal::FrameView> SessionVideoSource::next_frame(hal::TimePoint deadline) {
  return session_.next_frame(deadline);
}

void SessionVideoSource::stop() {
  session_.close();
}

hal::Status SessionVideoSource::set_control(hal::VideoControl, std::int32_t) {
  return hal::make_error(ErrorKind::unsupported,
                         "camera session: controls are locked by the session (camera.exposure_ms)");
}

hal::Result<std::int32_t> SessionVideoSource::get_control(hal::VideoControl) {
  return hal::make_error(ErrorKind::unsupported,
                         "camera session: controls are locked by the session (camera.exposure_ms)");
}

// ---- HardwareDevices ----

// Servo: termios port -> Dynamixel protocol 2.0 bus -> XL430 (servo.id).
hal::Status HardwareDevices::open_servo(const UnitConfig& c, const std::string& src,
                                        hal::Clock& clock, const HardwareOpeners& openers) {
  const std::string what = src + ": servo.endpoint";
  const Endpoint& e = c.servo_endpoint;
  if (e.scheme != EndpointScheme::serial)
    return invalid(
        what,
        fmt::format("'{}': the XL430 is on a serial port (serial:/dev/...?baud=1000000)", e.str()));
  SWARMLOC_TRY_ASSIGN(const SerialSettings s, serial_settings(e, what));
  if (c.servo_id < 0 || c.servo_id > 252)  // protocol 2.0 IDs 0..252 (253+ reserved, 254 broadcast)
    return invalid(src + ": servo.id", fmt::format("must be in 0..252, got {}", c.servo_id));
  auto port = openers.serial(e.path, s);
  if (!port) return open_failed(what, e, port.error());
  serial_ = std::move(port).value();
  dxl::BusOptions bo;
  bo.baud = s.baud;
  // Received bytes wait up to the FTDI latency timer in the adapter before the host sees them.
  if (s.ftdi_latency_ms) bo.adapter_latency = std::chrono::milliseconds(*s.ftdi_latency_ms);
  bus_ = std::make_unique<dxl::Bus>(*serial_, clock, bo);
  servo_ = std::make_unique<dxl::Xl430>(*bus_, static_cast<std::uint8_t>(c.servo_id),
                                        dxl::AngleMap(c.zero_step));
  return {};
}

// LiDAR: i2c-dev or MCP2221 -> LIDAR-Lite v3 driver, POWER_EN on a GPIO line when given.
hal::Status HardwareDevices::open_lidar(const UnitConfig& c, const std::string& src,
                                        hal::Clock& clock, const HardwareOpeners& openers) {
  const std::string what = src + ": lidar.endpoint";
  const Endpoint& e = c.lidar_endpoint;
  hal::Result<std::unique_ptr<hal::I2cBus>> bus = invalid(what, "unset");
  if (e.scheme == EndpointScheme::i2c) {
    SWARMLOC_TRY(only_params(e, what, {}));
    bus = openers.i2c(e.path);
  } else if (e.scheme == EndpointScheme::mcp2221) {
    SWARMLOC_TRY(only_params(e, what, {}));
    bus = openers.mcp2221(e.path,
                          clock);  // path = the adapter's USB serial number, empty = the only one
  } else {
    return invalid(
        what,
        fmt::format("'{}': the LIDAR-Lite is on an I2C bus (i2c:/dev/i2c-N or mcp2221:[serial])",
                    e.str()));
  }
  if (!bus) return open_failed(what, e, bus.error());
  i2c_ = std::move(bus).value();
  if (c.lidar_power_en) {
    const auto& g = *c.lidar_power_en;
    const std::string key = fmt::format("{}: lidar.power_en: {} line {}", src, g.chip, g.line);
    SWARMLOC_TRY_ASSIGN(power_en_, openers.gpio(g).with_context(key));
  }
  lidar::LidarConfig lc;
  lc.address = c.lidar_address;  // lidar.address: the driver programs a non-default one
  lidar_ = std::make_unique<lidar::LidarLiteV3>(*i2c_, clock, lc, power_en_.get());
  return {};
}

// Camera: V4L2 device through a CameraSession. The device is opened once here so that a
// wrong path fails at start-up naming camera.endpoint, not at the first frame.
hal::Status HardwareDevices::open_camera(const UnitConfig& c, const std::string& src,
                                         hal::Clock& clock, const HardwareOpeners& openers) {
  const std::string what = src + ": camera.endpoint";
  const Endpoint& e = c.camera_endpoint;
  if (e.scheme != EndpointScheme::v4l2)
    return invalid(what,
                   fmt::format("'{}': the camera is a V4L2 device (v4l2:/dev/videoN)", e.str()));
  SWARMLOC_TRY(only_params(e, what, {}));
  auto probe = openers.video(e.path);
  if (!probe) return open_failed(what, e, probe.error());
  auto modes = (*probe)->modes();
  if (!modes) return open_failed(what, e, modes.error());
  camera::ModeRequest req;
  req.width = c.camera_width;
  req.height = c.camera_height;
  req.formats = {hal::PixelFormat::uyvy, hal::PixelFormat::yuyv};
  if (auto m = camera::choose_mode(*modes, req); !m) return open_failed(what, e, m.error());
  probe->reset();  // the session reopens it at activate()
  auto video = openers.video;
  const std::string path = e.path;
  camera_ = std::make_unique<SessionVideoSource>([video, path] { return video(path); }, c, clock);
  return {};
}

hal::Result<std::unique_ptr<HardwareDevices>> HardwareDevices::open(
    const UnitConfig& c, hal::Clock& clock, const HardwareOpeners& openers) {
  auto opened = open_each(c, clock, openers);
  for (auto* e : {&opened.servo, &opened.lidar, &opened.camera})
    if (*e) return std::move(**e);
  return std::move(opened.devices);
}

HardwareDevices::Opened HardwareDevices::open_each(const UnitConfig& c, hal::Clock& clock,
                                                   const HardwareOpeners& openers) {
  const std::string src = source_of(c);
  Opened r;
  r.devices.reset(new HardwareDevices());
  auto& d = *r.devices;
  if (c.servo_endpoint.scheme != EndpointScheme::sim)
    if (auto s = d.open_servo(c, src, clock, openers); !s) {
      r.servo = s.error();
      d.servo_.reset();
      d.bus_.reset();
      d.serial_.reset();
    }
  if (c.lidar_endpoint.scheme != EndpointScheme::sim)
    if (auto s = d.open_lidar(c, src, clock, openers); !s) {
      r.lidar = s.error();
      d.lidar_.reset();
      d.power_en_.reset();
      d.i2c_.reset();
    }
  if (c.camera_endpoint.scheme != EndpointScheme::sim)
    if (auto s = d.open_camera(c, src, clock, openers); !s) {
      r.camera = s.error();
      d.camera_.reset();
    }
  return r;
}

}  // namespace swarmloc::runtime
