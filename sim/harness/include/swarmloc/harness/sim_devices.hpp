// The simulated hardware of one world unit, at each device's own protocol level, behind the
// HAL mocks: the XL430 twin on a SimStream (1 Mbaud, Protocol 2.0 packets),
// the LIDAR-Lite twin on a MockI2cBus with its POWER_EN line, and the camera twin
// (camera::sim::UvcCameraSim) whose frames are the world rendered from the head's angle at
// each frame's mid-exposure instant. The real drivers (dxl::Xl430, lidar::LidarLiteV3) talk
// to them exactly as to hardware; the wiring to the world happens at two seams only:
//   - before a render and before a LiDAR acquisition the servo twin's shaft angle is read and
//     given to World::set_head_angle (the head the camera and the beam turn with);
//   - the acquisition command (ACQ_COMMAND 0x03/0x04) on the I2C bus casts the beam in the
//     world and loads its range (and weak return / interference, §5.1.2, §5.3.1) into the twin.
#pragma once

#include <algorithm>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "swarmloc/camera/sim/uvc_camera_sim.hpp"
#include "swarmloc/dynamixel/bus.hpp"
#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/dynamixel/sim/sim_stream.hpp"
#include "swarmloc/dynamixel/xl430.hpp"
#include "swarmloc/hal/i2c.hpp"
#include "swarmloc/hal/mock/mock_gpio.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"
#include "swarmloc/hal/video.hpp"
#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"
#include "swarmloc/lidar_lite_v3/sim/lidar_lite_v3_sim.hpp"
#include "swarmloc/runtime/hardware.hpp"
#include "swarmloc/sim/world.hpp"

namespace swarmloc::harness {

inline constexpr std::uint32_t kServoBaud = 1'000'000;  // the thesis units' bus rate

// The I2C seam between the LiDAR driver and its twin: forwards every transfer to the mock bus
// and runs `on_acquire` just before an acquisition command reaches the twin.
class WorldLidarBus final : public hal::I2cBus {
 public:
  WorldLidarBus(hal::I2cBus& inner, std::function<void()> on_acquire)
      : inner_(inner), on_acquire_(std::move(on_acquire)) {}
  hal::Status transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                       std::span<std::uint8_t> read, hal::Duration timeout,
                       hal::I2cFraming framing) override;
  [[nodiscard]] std::string describe() const override { return inner_.describe(); }

 private:
  hal::I2cBus& inner_;
  std::function<void()> on_acquire_;
};

// The servo line as the driver sees it, with the head's angle sampled after every read: the
// history a late-delivered frame's mid-exposure angle is interpolated from.
class HeadSamplingStream final : public hal::ByteStream {
 public:
  HeadSamplingStream(hal::ByteStream& inner, std::function<void()> after_read)
      : inner_(inner), after_read_(std::move(after_read)) {}
  [[nodiscard]] std::string describe() const override { return inner_.describe(); }

 protected:
  hal::Status do_write(std::span<const std::uint8_t> data) override { return inner_.write(data); }
  hal::Result<std::size_t> do_read_some(std::span<std::uint8_t> buffer,
                                        hal::TimePoint deadline) override {
    auto r = inner_.read_some(buffer, deadline);
    after_read_();
    return r;
  }
  hal::Result<std::size_t> do_flush_input() override {
    SWARMLOC_TRY(inner_.flush_input());
    return std::size_t{0};
  }

 private:
  hal::ByteStream& inner_;
  std::function<void()> after_read_;
};

// Everything simulated for one unit, plus the real drivers on top of it. Its devices keep
// time on `clock` (default: the world clock). Device I/O blocks: a bus transaction or a wait
// for a frame sleeps on that clock. A harness running many units gives each its own clock,
// so one unit's I/O does not take the others' time (their hardware runs in parallel). A
// stand-alone device beside real ones (the bench, bench.hpp) keeps the system clock, as they do.
// The servo twin answers as `servo_id` (the unit's servo.id) at 1 Mbaud.
class SimUnitDevices {
 public:
  SimUnitDevices(sim::World& world, const sim::UnitSpec& spec, double exposure_ms,
                 std::uint64_t seed, hal::Clock* clock = nullptr, std::uint8_t servo_id = 1);
  SimUnitDevices(const SimUnitDevices&) = delete;
  SimUnitDevices& operator=(const SimUnitDevices&) = delete;

  [[nodiscard]] dxl::Xl430& servo() { return *servo_; }
  [[nodiscard]] lidar::LidarLiteV3& lidar() { return *lidar_; }
  [[nodiscard]] camera::sim::UvcCameraSim& camera() {
    return *camera_;
  }  // the twin (its test face)
  // The devices a unit process opens with `config`: the servo, the LiDAR and the camera
  // through a camera session (runtime::SessionVideoSource, as `swarmloc unit` opens a V4L2
  // camera), so the session's reopen after an unplug or a stall runs here too. Each call is a
  // new process's open: the previous session is closed first.
  runtime::UnitDevices attach(const runtime::UnitConfig& config);
  [[nodiscard]] runtime::SessionVideoSource* session() { return session_.get(); }
  // Test faces of the twins.
  [[nodiscard]] dxl::sim::SimXl430& servo_twin() { return *servo_twin_; }
  [[nodiscard]] lidar::sim::LidarLiteV3Sim& lidar_twin() { return lidar_twin_; }
  [[nodiscard]] hal::mock::MockI2cBus& i2c() { return i2c_; }
  [[nodiscard]] dxl::Bus& servo_bus() { return *bus_; }  // its retry/timeout counters
  [[nodiscard]] hal::Clock& clock() { return clock_; }   // the clock its devices keep time on

  // Advances the servo twin to now and gives its shaft angle to the world; returns it (rad).
  // Every call is kept (a second's worth) for head_angle_at.
  double sync_head();
  // The head's angle at `t` <= now, interpolated between the angles sync_head saw (every servo
  // transaction calls it): what a frame exposed at `t` shows.
  double head_angle_at(hal::TimePoint t);
  // When this unit's LiDAR last fired, in world seconds (interference needs to know who is firing).
  [[nodiscard]] std::optional<double> last_fire_s() const { return last_fire_s_; }
  // Other units' devices, to set their firing flags before this one's beam is cast.
  void set_peers(std::vector<SimUnitDevices*> peers) { peers_ = std::move(peers); }
  [[nodiscard]] const std::string& id() const { return id_; }
  [[nodiscard]] std::uint64_t acquisitions() const { return acquisitions_; }
  // The camera twin paints its frames' rows on the pool's threads (nullptr: on the caller's);
  // the frames are the same byte for byte.
  void set_render_pool(parallel::Pool* pool) noexcept { render_pool_ = pool; }

 private:
  void on_acquire();
  // The camera twin's frame exposed around `mid`: the world and the head then.
  hal::Status render_frame(hal::TimePoint mid, const hal::VideoConfig& config,
                           hal::mock::MockFrame& out);

  sim::World& world_;
  hal::Clock& clock_;
  std::string id_;
  int zero_step_;
  sim::UnitNoise noise_;
  std::mt19937_64 rng_;
  dxl::sim::SimBus sim_bus_;
  dxl::sim::SimXl430* servo_twin_;
  std::unique_ptr<dxl::sim::SimStream> stream_;
  std::unique_ptr<HeadSamplingStream> sampled_stream_;
  std::unique_ptr<dxl::Bus> bus_;
  std::unique_ptr<dxl::Xl430> servo_;
  hal::mock::MockI2cBus i2c_;
  lidar::sim::LidarLiteV3Sim lidar_twin_;
  hal::mock::MockGpioLine power_;
  std::unique_ptr<WorldLidarBus> lidar_bus_;
  std::unique_ptr<lidar::LidarLiteV3> lidar_;
  std::mt19937_64 camera_rng_;  // the rendered frames' pixel noise
  std::unique_ptr<camera::sim::UvcCameraSim> camera_;
  std::unique_ptr<runtime::SessionVideoSource> session_;
  std::deque<std::pair<hal::TimePoint, double>> head_history_;
  std::optional<double> last_fire_s_;
  std::vector<SimUnitDevices*> peers_;
  std::uint64_t acquisitions_ = 0;
  parallel::Pool* render_pool_ = nullptr;
};

}  // namespace swarmloc::harness
