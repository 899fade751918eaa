// The real-hardware endpoints of unit.yaml (runtime::HardwareDevices): endpoint parameters,
// the sim/real rule, open failures naming key and device, and the wiring through seams: the
// XL430 behind a real termios pty with the Dynamixel simulator on the other side, the
// LIDAR-Lite twin on a mock I2C bus, a mock V4L2 camera through the CameraSession.
#include <catch2/catch.hpp>

#include <cstring>
#include <memory>

#include "swarmloc/dynamixel/control_table.hpp"
#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/dynamixel/sim/sim_server.hpp"
#include "swarmloc/hal/linux/serial_port.hpp"
#include "swarmloc/hal/mock/mock_gpio.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"
#include "swarmloc/hal/mock/mock_video.hpp"
#include "swarmloc/lidar_lite_v3/sim/lidar_lite_v3_sim.hpp"
#include "swarmloc/runtime/hardware.hpp"
#include "swarmloc/transport/in_process.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;
using Catch::Contains;

namespace {

runtime::UnitConfig config_from(const std::string& servo, const std::string& lidar,
                                const std::string& camera, const std::string& extra_lidar = "") {
  const std::string yaml =
      "unit: S1\n"
      "servo: {endpoint: \"" +
      servo +
      "\", id: 1, zero_step: 2037}\n"
      "lidar: {endpoint: \"" +
      lidar + "\", require_schedule: false, model: {k: 0.1007, b: 2.6578}" + extra_lidar +
      "}\n"
      "camera: {endpoint: \"" +
      camera +
      "\", width: 64, height: 48, exposure_ms: 8}\n"
      "detector: {rate_hz: 10, particles: 200}\n"
      "targets:\n  - {id: S2, upper: {hue: [84, 96]}, lower: {hue: [149, 161]}}\n";
  auto c = runtime::parse_unit_config(yaml, "unit.yaml");
  REQUIRE(c.ok());
  return std::move(c).value();
}

std::vector<hal::VideoMode> small_modes(hal::PixelFormat f = hal::PixelFormat::uyvy) {
  return {hal::VideoMode{f, 64, 48, {hal::FrameInterval{1, 30}}}};
}

// A grey UYVY picture: nothing for the detector to find, which is all the wiring test needs.
hal::Status grey(std::uint32_t, hal::TimePoint, const hal::VideoConfig& c,
                 hal::mock::MockFrame& out) {
  out.stride = c.width * 2;
  out.data.assign(static_cast<std::size_t>(out.stride) * c.height, 128);
  return {};
}

// The devices of one unit: XL430 twin behind a pty, LIDAR-Lite twin on a mock bus, mock camera.
struct Bench {
  static constexpr std::uint32_t kBaud = 1'000'000;
  hal::SystemClock& clock = hal::SystemClock::instance();
  dxl::sim::SimBus dxl_sim;
  dxl::sim::SimXl430* twin = nullptr;
  hal::sys::PtyPair pty;
  std::unique_ptr<dxl::sim::SimServer> server;
  lidar::sim::LidarLiteV3Sim lidar_twin{clock};
  hal::mock::MockVideoSource* last_camera = nullptr;  // valid while camera_alive
  std::weak_ptr<int> camera_alive;
  int video_opens = 0;
  std::string video_path, i2c_path;
  runtime::HardwareOpeners openers = runtime::HardwareOpeners::linux_defaults();

  Bench() {
    auto& s = dxl_sim.add(1);
    twin = &s;
    s.poke(dxl::reg::baud_rate.address, 1, *dxl::code_from_baud(kBaud));
    s.poke(dxl::reg::return_delay_time.address, 1, 0);
    auto p = hal::sys::open_pty_master();
    REQUIRE(p.ok());
    pty = std::move(*p);
    server = std::make_unique<dxl::sim::SimServer>(dxl_sim, *pty.master, clock);
    server->start();
    lidar_twin.set_true_range_mm(2000);
    openers.i2c = [this](const std::string& path) -> hal::Result<std::unique_ptr<hal::I2cBus>> {
      i2c_path = path;
      auto bus = std::make_unique<hal::mock::MockI2cBus>(clock, path);
      bus->set_logging(false);
      bus->attach(lidar_twin);
      return std::unique_ptr<hal::I2cBus>(std::move(bus));
    };
    openers.video =
        [this](const std::string& path) -> hal::Result<std::unique_ptr<hal::VideoSource>> {
      video_path = path;
      ++video_opens;
      // The generator lives exactly as long as the source: its token tells a test when the
      // unit has closed (destroyed) the camera, after which last_camera dangles.
      auto token = std::make_shared<int>(0);
      camera_alive = token;
      hal::mock::FrameGenerator gen =
          [g = grey, token](std::uint32_t seq, hal::TimePoint t, const hal::VideoConfig& c,
                            hal::mock::MockFrame& out) { return g(seq, t, c, out); };
      auto v =
          std::make_unique<hal::mock::MockVideoSource>(clock, small_modes(), std::move(gen), path);
      last_camera = v.get();
      return std::unique_ptr<hal::VideoSource>(std::move(v));
    };
  }
  ~Bench() { server->stop(); }
  std::string servo_endpoint() const { return "serial:" + pty.slave_path + "?baud=1000000"; }
};

}  // namespace

TEST_CASE("serial endpoint parameters: baud and FTDI latency, checked") {
  auto e =
      runtime::parse_endpoint("serial:/dev/ttyUSB0?baud=1000000&latency_ms=1", "servo.endpoint");
  REQUIRE(e.ok());
  auto s = runtime::serial_settings(*e, "unit.yaml: servo.endpoint");
  REQUIRE(s.ok());
  CHECK(s->baud == 1'000'000);
  REQUIRE(s->ftdi_latency_ms);
  CHECK(*s->ftdi_latency_ms == 1);
  auto plain = runtime::serial_settings(*runtime::parse_endpoint("serial:/dev/ttyUSB0", "x"), "x");
  REQUIRE(plain.ok());
  CHECK(plain->baud == 57600);  // XL430 factory default
  CHECK_FALSE(plain->ftdi_latency_ms);

  const std::pair<const char*, const char*> bad[] = {
      {"serial:/dev/ttyUSB0?baud=fast", "baud must be an integer"},
      {"serial:/dev/ttyUSB0?baud=1000000x", "baud must be an integer"},
      {"serial:/dev/ttyUSB0?baud=300", "baud must be in 9600..4500000"},
      {"serial:/dev/ttyUSB0?latency_ms=0", "latency_ms must be in 1..255"},
      {"serial:/dev/ttyUSB0?bauds=1000000", "unknown parameter 'bauds'"},
  };
  for (const auto& [text, why] : bad) {
    INFO(text);
    auto s2 =
        runtime::serial_settings(*runtime::parse_endpoint(text, "x"), "unit.yaml: servo.endpoint");
    REQUIRE_FALSE(s2.ok());
    CHECK_THAT(s2.error().message, Contains("unit.yaml: servo.endpoint") && Contains(why));
  }
}

TEST_CASE("sim: for all three devices or for none") {
  CHECK(*runtime::all_simulated(config_from("sim:", "sim:", "sim:")));
  CHECK_FALSE(*runtime::all_simulated(
      config_from("serial:/dev/ttyUSB0", "i2c:/dev/i2c-1", "v4l2:/dev/video0")));
  auto mixed = runtime::all_simulated(config_from("serial:/dev/ttyUSB0", "i2c:/dev/i2c-1", "sim:"));
  REQUIRE_FALSE(mixed.ok());
  CHECK_THAT(mixed.error().message,
             Contains("unit.yaml: camera.endpoint") && Contains("cannot be mixed"));
  auto mixed2 = runtime::all_simulated(config_from("sim:", "mcp2221:", "sim:"));
  REQUIRE_FALSE(mixed2.ok());
  CHECK_THAT(mixed2.error().message, Contains("lidar.endpoint"));
}

TEST_CASE("simulation_of: real devices, a scenario's world, or sim: devices on the bench") {
  using runtime::Simulation;
  CHECK(*runtime::simulation_of(config_from("serial:/dev/ttyUSB0", "i2c:/dev/i2c-1",
                                            "v4l2:/dev/video0")) == Simulation::none);
  // Without sim.scenario every sim: device stands alone, beside real ones or not.
  CHECK(*runtime::simulation_of(config_from("serial:/dev/ttyUSB0", "i2c:/dev/i2c-1", "sim:")) ==
        Simulation::bench);
  CHECK(*runtime::simulation_of(config_from("sim:", "sim:", "sim:")) == Simulation::bench);
  auto world = config_from("sim:", "sim:", "sim:");
  world.sim_scenario = "fig-3.1";
  CHECK(*runtime::simulation_of(world) == Simulation::world);
  // A world's devices share it: a real one among them is refused, naming the key and why.
  world.lidar_endpoint = *runtime::parse_endpoint("mcp2221:", "lidar.endpoint");
  auto mixed = runtime::simulation_of(world);
  REQUIRE_FALSE(mixed.ok());
  CHECK_THAT(mixed.error().message, Contains("unit.yaml: lidar.endpoint: 'mcp2221:'") &&
                                        Contains("sim.scenario 'fig-3.1'") &&
                                        Contains("remove sim.scenario"));
}

TEST_CASE("open_each opens every real device on its own and keeps each failure") {
  hal::ManualClock clock;
  auto opened = runtime::HardwareDevices::open_each(
      config_from("serial:/dev/swarmloc-no-such-tty", "i2c:/dev/swarmloc-no-such-i2c", "sim:"),
      clock);
  REQUIRE(opened.servo);
  CHECK(opened.servo->kind == hal::ErrorKind::not_found);
  CHECK_THAT(opened.servo->message, Contains("servo.endpoint"));
  REQUIRE(opened.lidar);  // the servo's failure did not hide it
  CHECK_THAT(opened.lidar->message, Contains("lidar.endpoint"));
  CHECK_FALSE(opened.camera);  // sim: is the caller's
  const auto d = opened.devices->devices();
  CHECK(d.servo == nullptr);
  CHECK(d.lidar == nullptr);
  CHECK(d.camera == nullptr);
}

TEST_CASE("lidar.power_en names a GPIO line and its errors name the key") {
  auto c = config_from(
      "sim:", "sim:", "sim:", ", power_en: {chip: gpiochip0, line: 17, active_low: true}");
  REQUIRE(c.lidar_power_en);
  CHECK(c.lidar_power_en->chip == "gpiochip0");
  CHECK(c.lidar_power_en->line == 17);
  CHECK(c.lidar_power_en->active_low);
  CHECK_FALSE(config_from("sim:", "sim:", "sim:").lidar_power_en);
  const std::pair<const char*, const char*> bad[] = {
      {"{line: 17}", "lidar.power_en.chip"},
      {"{chip: gpiochip0}", "lidar.power_en.line"},
      {"{chip: gpiochip0, line: seventeen}", "lidar.power_en.line"},
      {"{chip: gpiochip0, line: 1, pin: 2}", "lidar.power_en.pin"},
  };
  for (const auto& [g, key] : bad) {
    INFO(g);
    const std::string yaml =
        std::string(
            "unit: S1\nlidar: {endpoint: \"i2c:/dev/i2c-1\", model: {k: 0.1, b: 2}, power_en: ") +
        g + "}\ntargets: [{id: S2}]\n";
    auto r = runtime::parse_unit_config(yaml, "unit.yaml");
    REQUIRE_FALSE(r.ok());
    CHECK_THAT(r.error().message,
               Contains(std::string("unit.yaml:2: ") + key));  // lidar: is line 2
  }
}

TEST_CASE("the serial endpoint opens the termios port and the XL430 answers through it") {
  Bench b;
  auto hw = runtime::HardwareDevices::open(
      config_from(b.servo_endpoint(), "i2c:/dev/i2c-7", "v4l2:/dev/video3"), b.clock, b.openers);
  REQUIRE(hw.ok());
  CHECK(b.i2c_path == "/dev/i2c-7");
  CHECK(b.video_path == "/dev/video3");
  // Register traffic over the pty at 1 Mbaud: the simulator's present position, written by us.
  b.twin->set_present_position_steps(1234);
  auto pos = (*hw)->servo().present_position_steps();
  REQUIRE(pos.ok());
  CHECK(*pos == 1234);
  REQUIRE((*hw)->servo().set_torque(true).ok());
  CHECK(b.twin->peek(dxl::reg::torque_enable.address, 1) == 1);
}

TEST_CASE(
    "the wired devices run the unit runtime: configure pings and initializes, activate streams") {
  Bench b;
  auto cfg = config_from(b.servo_endpoint(), "i2c:/dev/i2c-1", "v4l2:/dev/video0");
  auto hw = runtime::HardwareDevices::open(cfg, b.clock, b.openers);
  REQUIRE(hw.ok());
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("S1");
  runtime::UnitRuntime rt(cfg, (*hw)->devices(), *ep, b.clock, runtime::null_sink());
  REQUIRE(rt.configure().ok());
  REQUIRE(rt.activate().ok());
  CHECK(rt.state() == runtime::State::active);
  REQUIRE(b.last_camera);
  CHECK(b.last_camera->streaming());
  // Exposure locked to camera.exposure_ms (V4L2 units of 100 µs), auto modes off.
  CHECK(*b.last_camera->get_control(hal::VideoControl::exposure_absolute) == 80);
  CHECK(*b.last_camera->get_control(hal::VideoControl::auto_exposure) == 0);
  CHECK(b.twin->peek(dxl::reg::torque_enable.address, 1) == 1);
  const auto until = b.clock.now() + 400ms;
  while (b.clock.now() < until) {
    auto next = rt.step();
    REQUIRE(next.ok());
    b.clock.sleep_until(std::min(*next, until));
  }
  CHECK(rt.stats().frames >= 2);
  CHECK(rt.stats().encoder_samples >= 10);
  CHECK(rt.stats().device_errors == 0);
  rt.stop();
  CHECK(b.camera_alive.expired());  // stop() released the camera (stopped streaming and closed it)
  CHECK(b.twin->peek(dxl::reg::torque_enable.address, 1) == 0);
}

TEST_CASE("camera frames keep the start-of-exposure stamp: the runtime adds exposure/2 once") {
  hal::ManualClock clock;
  hal::mock::MockVideoSource* cam = nullptr;
  runtime::SessionVideoSource src(
      [&]() -> hal::Result<std::unique_ptr<hal::VideoSource>> {
        auto v = std::make_unique<hal::mock::MockVideoSource>(clock, small_modes(), grey);
        cam = v.get();
        return std::unique_ptr<hal::VideoSource>(std::move(v));
      },
      config_from("sim:", "sim:", "sim:"), clock);
  REQUIRE(src.start({}).ok());
  clock.advance(100ms);
  auto f = src.next_frame(clock.now());
  REQUIRE(f.ok());
  // The mock stamps frame n at start + n/30 s; with a shift the stamp would be 4 ms later.
  const auto since_start = f->timestamp.time_since_epoch();
  CHECK(since_start %
            std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(1.0 / 30)) <
        1ms);
  CHECK(f->format == hal::PixelFormat::uyvy);
  // Unplugged and back: the session reopens on its own.
  cam->disconnect();
  auto lost = src.next_frame(clock.now());
  REQUIRE_FALSE(lost.ok());
  CHECK(lost.error().kind == hal::ErrorKind::disconnected);
  clock.advance(1500ms);
  // The first call after reopen_interval reopens (the new stream has no frame yet at once).
  (void)src.next_frame(clock.now());
  CHECK(src.session().is_open());
  CHECK(src.session().reconnects() == 1);
  clock.advance(100ms);
  auto back = src.next_frame(clock.now());
  INFO((back.ok() ? std::string() : back.error().describe()));
  REQUIRE(back.ok());
}

TEST_CASE("open failures name the config key and the device") {
  Bench b;
  SECTION("a nonexistent V4L2 node (the real backend)") {
    b.openers.video = runtime::HardwareOpeners::linux_defaults().video;
    auto hw = runtime::HardwareDevices::open(
        config_from(b.servo_endpoint(), "i2c:/dev/i2c-1", "v4l2:/dev/video99"), b.clock, b.openers);
    REQUIRE_FALSE(hw.ok());
    CHECK(hw.error().kind == hal::ErrorKind::not_found);
    CHECK_THAT(hw.error().message,
               Contains("unit.yaml: camera.endpoint") && Contains("/dev/video99"));
  }
  SECTION("a camera without an uncompressed mode the detector can sample") {
    b.openers.video =
        [&](const std::string& path) -> hal::Result<std::unique_ptr<hal::VideoSource>> {
      return std::unique_ptr<hal::VideoSource>(std::make_unique<hal::mock::MockVideoSource>(
          b.clock, small_modes(hal::PixelFormat::mjpeg), grey, path));
    };
    auto hw = runtime::HardwareDevices::open(
        config_from(b.servo_endpoint(), "i2c:/dev/i2c-1", "v4l2:/dev/video0"), b.clock, b.openers);
    REQUIRE_FALSE(hw.ok());
    CHECK_THAT(hw.error().message,
               Contains("unit.yaml: camera.endpoint") && Contains("v4l2:/dev/video0"));
  }
  SECTION("a nonexistent serial port (the real termios backend)") {
    auto hw = runtime::HardwareDevices::open(
        config_from("serial:/dev/swarmloc-nope?baud=1000000", "i2c:/dev/i2c-1", "v4l2:/dev/video0"),
        b.clock, b.openers);
    REQUIRE_FALSE(hw.ok());
    CHECK(hw.error().kind == hal::ErrorKind::not_found);
    CHECK_THAT(hw.error().message,
               Contains("unit.yaml: servo.endpoint") && Contains("/dev/swarmloc-nope"));
  }
  SECTION("a serial port already in use (exclusive open)") {
    auto first = hal::sys::open_serial_port(b.pty.slave_path, {1'000'000, true, std::nullopt});
    REQUIRE(first.ok());
    auto hw = runtime::HardwareDevices::open(
        config_from(b.servo_endpoint(), "i2c:/dev/i2c-1", "v4l2:/dev/video0"), b.clock, b.openers);
    REQUIRE_FALSE(hw.ok());
    CHECK(hw.error().kind == hal::ErrorKind::busy);
    CHECK_THAT(hw.error().message, Contains("servo.endpoint") && Contains(b.pty.slave_path));
  }
  SECTION("a nonexistent i2c-dev node (the real backend)") {
    b.openers.i2c = runtime::HardwareOpeners::linux_defaults().i2c;
    auto hw = runtime::HardwareDevices::open(
        config_from(b.servo_endpoint(), "i2c:/dev/i2c-99", "v4l2:/dev/video0"), b.clock, b.openers);
    REQUIRE_FALSE(hw.ok());
    CHECK(hw.error().kind == hal::ErrorKind::not_found);
    CHECK_THAT(hw.error().message,
               Contains("unit.yaml: lidar.endpoint") && Contains("/dev/i2c-99"));
  }
  SECTION("the MCP2221 endpoint goes to its opener with the serial number") {
    std::string asked;
    b.openers.mcp2221 = [&](const std::string& serial,
                            hal::Clock&) -> hal::Result<std::unique_ptr<hal::I2cBus>> {
      asked = serial;
      return hal::make_error(hal::ErrorKind::not_found, "no MCP2221 with serial " + serial);
    };
    auto hw = runtime::HardwareDevices::open(
        config_from(b.servo_endpoint(), "mcp2221:0001234", "v4l2:/dev/video0"), b.clock, b.openers);
    REQUIRE_FALSE(hw.ok());
    CHECK(asked == "0001234");
    CHECK_THAT(hw.error().message,
               Contains("unit.yaml: lidar.endpoint") && Contains("mcp2221:0001234"));
  }
  SECTION("a POWER_EN line that cannot be had") {
    b.openers.gpio =
        [](const runtime::GpioLineConfig& g) -> hal::Result<std::unique_ptr<hal::GpioLine>> {
      return hal::make_error(hal::ErrorKind::busy,
                             "line " + std::to_string(g.line) + " held by 'sysfs'");
    };
    auto hw = runtime::HardwareDevices::open(
        config_from(b.servo_endpoint(), "i2c:/dev/i2c-1", "v4l2:/dev/video0",
                    ", power_en: {chip: gpiochip0, line: 17}"),
        b.clock, b.openers);
    REQUIRE_FALSE(hw.ok());
    CHECK(hw.error().kind == hal::ErrorKind::busy);
    CHECK_THAT(hw.error().message,
               Contains("unit.yaml: lidar.power_en") && Contains("gpiochip0 line 17"));
  }
  SECTION("a POWER_EN line, when given, is handed to the LIDAR-Lite driver") {
    hal::mock::MockGpioLine* line = nullptr;
    b.openers.gpio =
        [&](const runtime::GpioLineConfig& g) -> hal::Result<std::unique_ptr<hal::GpioLine>> {
      auto l = std::make_unique<hal::mock::MockGpioLine>(b.clock, g.chip, g.active_low);
      line = l.get();
      return std::unique_ptr<hal::GpioLine>(std::move(l));
    };
    auto hw = runtime::HardwareDevices::open(
        config_from(b.servo_endpoint(), "i2c:/dev/i2c-1", "v4l2:/dev/video0",
                    ", power_en: {chip: gpiochip2, line: 5}"),
        b.clock, b.openers);
    REQUIRE(hw.ok());
    REQUIRE(line);
    CHECK(line->describe() == "gpiochip2");
    b.lidar_twin.follow_power_line(*line);
    REQUIRE((*hw)->lidar().power_cycle("test").ok());
    // The driver drove POWER_EN low, then high again, and the twin followed it.
    const auto edges = line->edges();
    REQUIRE(edges.size() >= 2);
    CHECK(line->level());
    CHECK(b.lidar_twin.powered());
    CHECK((*hw)->lidar().stats().recoveries == 1);
  }
  SECTION("wrong schemes for a device") {
    auto hw = runtime::HardwareDevices::open(
        config_from("i2c:/dev/i2c-1", "i2c:/dev/i2c-1", "v4l2:/dev/video0"), b.clock, b.openers);
    REQUIRE_FALSE(hw.ok());
    CHECK_THAT(hw.error().message,
               Contains("unit.yaml: servo.endpoint") && Contains("serial port"));
    auto hw2 = runtime::HardwareDevices::open(
        config_from(b.servo_endpoint(), "v4l2:/dev/video0", "v4l2:/dev/video0"), b.clock,
        b.openers);
    REQUIRE_FALSE(hw2.ok());
    CHECK_THAT(hw2.error().message, Contains("unit.yaml: lidar.endpoint") && Contains("I2C bus"));
    auto hw3 = runtime::HardwareDevices::open(
        config_from(b.servo_endpoint(), "i2c:/dev/i2c-1?speed=400k", "v4l2:/dev/video0"), b.clock,
        b.openers);
    REQUIRE_FALSE(hw3.ok());
    CHECK_THAT(hw3.error().message,
               Contains("lidar.endpoint") && Contains("unknown parameter 'speed'"));
  }
}
