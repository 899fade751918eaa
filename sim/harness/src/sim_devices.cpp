#include "swarmloc/harness/sim_devices.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "swarmloc/hal/borrowed_video.hpp"
#include "swarmloc/lidar_lite_v3/registers.hpp"

namespace swarmloc::harness {

namespace {

using namespace std::chrono_literals;
using hal::ErrorKind;

// A LiDAR counts as firing for this long after its acquisition command (one 20 Hz period
// plus margin): what the other unit's receiver would see.
constexpr double kFiringWindowS = 0.060;

}  // namespace

// ---- LiDAR seam -----------------------------------------------------------------------------

hal::Status WorldLidarBus::transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                                    std::span<std::uint8_t> read, hal::Duration timeout,
                                    hal::I2cFraming framing) {
  if (write.size() == 2 && write[0] == lidar::reg::kAcqCommand &&
      (write[1] == lidar::reg::kCmdMeasureNoCorrection ||
       write[1] == lidar::reg::kCmdMeasureWithCorrection))
    on_acquire_();
  return inner_.transfer(addr7, write, read, timeout, framing);
}

// ---- one unit -------------------------------------------------------------------------------

SimUnitDevices::SimUnitDevices(sim::World& world, const sim::UnitSpec& spec, double exposure_ms,
                               std::uint64_t seed, hal::Clock* clock, std::uint8_t servo_id)
    : world_(world),
      clock_(clock ? *clock : static_cast<hal::Clock&>(world.clock())),
      id_(spec.id),
      zero_step_(spec.noise.servo_zero_step),
      noise_(spec.noise),
      rng_(seed),
      servo_twin_(&sim_bus_.add(servo_id)),
      i2c_(clock_, "sim:" + spec.id),
      lidar_twin_(clock_, static_cast<std::uint16_t>(0x5a00 + (seed & 0xff)), seed ^ 0x11d4),
      power_(clock_, "sim:POWER_EN " + spec.id) {
  // Baud Rate (8) code 3 = 1 Mbps; the head starts where its zero step points.
  servo_twin_->poke(dxl::reg::baud_rate.address, 1, 3);
  servo_twin_->set_present_position_steps(zero_step_);
  stream_ = std::make_unique<dxl::sim::SimStream>(sim_bus_, clock_, kServoBaud);
  dxl::BusOptions bo;
  bo.baud = kServoBaud;
  bo.adapter_latency = 1ms;  // U2D2 with the udev latency rule
  sampled_stream_ = std::make_unique<HeadSamplingStream>(*stream_, [this] { (void)sync_head(); });
  bus_ = std::make_unique<dxl::Bus>(*sampled_stream_, clock_, bo);
  servo_ = std::make_unique<dxl::Xl430>(*bus_, servo_id, dxl::AngleMap(zero_step_));

  i2c_.set_logging(false);  // a long run would otherwise keep every transfer
  i2c_.attach(lidar_twin_);
  lidar_twin_.set_unit_model({noise_.lidar.k, noise_.lidar.b, noise_.lidar.sigma_cm});
  lidar_twin_.follow_power_line(power_);
  lidar_bus_ = std::make_unique<WorldLidarBus>(i2c_, [this] { on_acquire(); });
  lidar_ = std::make_unique<lidar::LidarLiteV3>(*lidar_bus_, clock_, lidar::LidarConfig{}, &power_);
  const camera::sim::UvcCameraSim::Timing timing{exposure_ms, spec.noise.camera_latency_ms,
                                                 spec.noise.camera_latency_jitter_ms};
  auto render = [this](std::uint32_t, hal::TimePoint mid, const hal::VideoConfig& c,
                       hal::mock::MockFrame& out) { return render_frame(mid, c, out); };
  camera_rng_.seed(seed ^ 0xca3e7a);
  camera_ = std::make_unique<camera::sim::UvcCameraSim>(
      clock_, world.camera().width, world.camera().height, std::move(render), timing,
      seed ^ 0xca3e7a, "sim:camera " + id_);
}

hal::Status SimUnitDevices::render_frame(hal::TimePoint mid, const hal::VideoConfig& config,
                                         hal::mock::MockFrame& out) {
  // The image shows the head and the world at its mid-exposure instant, which is past by now.
  const double head = head_angle_at(mid);
  out.stride = config.width * 2;
  out.data.resize(static_cast<std::size_t>(out.stride) * config.height);
  world_.set_look_back(clock_.now() - mid);
  const auto rendered = world_.render(id_, head, out.data, hal::PixelFormat::uyvy, out.stride,
                                      camera_rng_, render_pool_);
  world_.set_look_back({});
  return rendered;
}

runtime::UnitDevices SimUnitDevices::attach(const runtime::UnitConfig& config) {
  session_.reset();
  camera::VideoFactory open_node = [this]() -> hal::Result<std::unique_ptr<hal::VideoSource>> {
    if (camera_->disconnected())
      return hal::make_error(ErrorKind::not_found,
                             camera_->describe() + ": no such device (unplugged)");
    return std::unique_ptr<hal::VideoSource>(std::make_unique<hal::BorrowedVideoSource>(*camera_));
  };
  session_ = std::make_unique<runtime::SessionVideoSource>(std::move(open_node), config, clock_);
  return {servo_.get(), lidar_.get(), session_.get()};
}

double SimUnitDevices::sync_head() {
  const auto now = clock_.now();
  sim_bus_.advance_to(now);
  const double angle = (servo_twin_->present_position_steps() - zero_step_) * dxl::kRadPerStep;
  (void)world_.set_head_angle(id_, angle);
  if (!head_history_.empty() && head_history_.back().first == now)
    head_history_.back().second = angle;
  else
    head_history_.emplace_back(now, angle);
  while (head_history_.size() > 2 && now - head_history_.front().first > std::chrono::seconds(1))
    head_history_.pop_front();
  return geometry::wrap_angle(angle);
}

double SimUnitDevices::head_angle_at(hal::TimePoint t) {
  const double now_angle = sync_head();
  const auto after = std::lower_bound(head_history_.begin(), head_history_.end(), t,
                                      [](const auto& s, hal::TimePoint x) { return s.first < x; });
  if (after == head_history_.end()) return now_angle;
  if (after == head_history_.begin() || after->first == t)
    return geometry::wrap_angle(after->second);
  const auto& [t1, a1] = *after;
  const auto& [t0, a0] = *std::prev(after);
  const double w = std::chrono::duration<double>(t - t0).count() /
                   std::chrono::duration<double>(t1 - t0).count();
  return geometry::wrap_angle(a0 + w * (a1 - a0));
}

void SimUnitDevices::on_acquire() {
  // World time, not this unit's clock: every unit keeps its own (hours apart, ppm off), and
  // whether two LiDARs fire together is a fact of the world.
  const double now_s = world_.time_s();
  const double head = sync_head();
  for (auto* p : peers_)
    (void)world_.set_lidar_firing(p->id(),
                                  p->last_fire_s() && now_s - *p->last_fire_s() < kFiringWindowS);
  last_fire_s_ = now_s;
  ++acquisitions_;
  auto beam = world_.cast_beam(id_, head);
  if (!beam) return;
  double range = beam->range_mm;
  double weak = 0.0;
  if (beam->weak) {
    weak = 1.0;
  } else if (beam->interfered) {
    // The other LiDAR's pulses correlate anywhere in the window (§5.3.1).
    range = std::uniform_real_distribution<double>(10.0, std::max(20.0, range))(rng_);
  } else if (beam->landmark_fraction > 0.5 && noise_.weak_return_rate > 0) {
    weak = std::min(1.0, noise_.weak_return_rate * std::pow(range / 5000.0, 2));
  }
  lidar_twin_.set_weak_return_probability(weak);
  lidar_twin_.set_true_range_mm(std::clamp(range, lidar::sim::LidarLiteV3Sim::kMinRangeMm,
                                           lidar::sim::LidarLiteV3Sim::kMaxRangeMm));
}

}  // namespace swarmloc::harness
