#include "swarmloc/harness/sim_devices.hpp"

#include <fmt/format.h>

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

// ---- camera ---------------------------------------------------------------------------------

SimCamera::SimCamera(sim::World& world, hal::ManualClock& clock, std::string unit,
                     std::function<double(hal::TimePoint)> head_angle_at, Timing timing, std::uint64_t seed)
    : world_(world),
      clock_(clock),
      unit_(std::move(unit)),
      head_angle_at_(std::move(head_angle_at)),
      timing_(timing),
      seed_(seed),
      rng_(seed) {
  using C = hal::VideoControl;
  controls_[static_cast<std::size_t>(C::auto_exposure)] = 1;
  controls_[static_cast<std::size_t>(C::exposure_absolute)] = static_cast<std::int32_t>(std::lround(timing_.exposure_ms * 10));
  controls_[static_cast<std::size_t>(C::auto_white_balance)] = 1;
  controls_[static_cast<std::size_t>(C::white_balance_temperature)] = 4600;
}

hal::Duration SimCamera::stamp_delay(std::int64_t index) const {
  // Drawn from the frame's index, not in delivery order: a frame's stamp is the same whenever
  // (and whether) the host asks for it.
  std::mt19937_64 g(seed_ ^ (static_cast<std::uint64_t>(index) * 0x9e3779b97f4a7c15ULL));
  const double jitter = timing_.latency_jitter_ms > 0 ? std::normal_distribution<double>(0.0, timing_.latency_jitter_ms)(g) : 0.0;
  const double ms = timing_.exposure_ms / 2 + std::max(0.0, timing_.latency_ms + jitter);
  return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double, std::milli>(ms));
}

hal::Result<std::vector<hal::VideoMode>> SimCamera::modes() {
  hal::VideoMode m;
  m.format = hal::PixelFormat::uyvy;  // the See3CAM_130's uncompressed format
  m.width = world_.camera().width;
  m.height = world_.camera().height;
  m.intervals = {{1, 30}};
  return std::vector<hal::VideoMode>{m};
}

hal::Status SimCamera::start(const hal::VideoConfig& config) {
  if (unplugged_) return hal::make_error(ErrorKind::disconnected, describe() + ": unplugged");
  if (config.width != world_.camera().width || config.height != world_.camera().height)
    return hal::make_error(ErrorKind::unsupported,
                           fmt::format("{}: {}x{} not offered (the world camera is {}x{})", describe(), config.width,
                                       config.height, world_.camera().width, world_.camera().height));
  config_ = config;
  config_.format = hal::PixelFormat::uyvy;
  buffer_.assign(static_cast<std::size_t>(config_.width) * config_.height * 2, 0);
  streaming_ = true;
  stalled_ = false;  // opened again: the driver submits its transfers anew
  queue_error_pending_ = false;
  restart_stream();
  return {};
}

// STREAMON: a new frame grid from now, sequence numbers from 0 (as uvcvideo counts them).
void SimCamera::restart_stream() {
  start_ = clock_.now();
  last_index_ = -1;
  sequence_ = 0;
}

// A blocking wait that found no frame returns at its deadline.
hal::Result<hal::FrameView> SimCamera::wait_out(hal::TimePoint deadline) {
  if (deadline > clock_.now()) clock_.advance_to(deadline);
  return hal::make_error(ErrorKind::timeout, describe() + ": no frame before the deadline");
}

hal::Result<hal::FrameView> SimCamera::next_frame(hal::TimePoint deadline) {
  if (unplugged_) return hal::make_error(ErrorKind::disconnected, describe() + ": unplugged");
  if (!streaming_) return hal::make_error(ErrorKind::invalid_argument, describe() + ": not streaming");
  if (stalled_) return wait_out(deadline);  // nothing arrives
  if (queue_error_pending_) {  // EIO from DQBUF: STREAMOFF, every buffer queued again, STREAMON
    queue_error_pending_ = false;
    ++stats_.stream_restarts;
    restart_stream();
  }
  const hal::Duration mean_delay =
      std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double, std::milli>(mean_stamp_delay_ms()));
  auto delivered = [&](std::int64_t k) { return mid_exposure(k) + stamp_delay(k); };
  std::int64_t index = 0;
  for (;;) {
    const auto now = clock_.now();
    // The newest frame whose first payload has reached the host: from the mean delay one
    // frame too late at most (the jitter is far below a frame), then back to the first one in.
    index = std::max<std::int64_t>(-1, (now - start_ + kFrame - mean_delay) / kFrame);
    while (index >= 0 && delivered(index) > now) --index;
    if (index <= last_index_) {  // no new frame yet: wait for the next one
      const hal::TimePoint next = delivered(last_index_ + 1);
      if (next > deadline) return wait_out(deadline);
      clock_.advance_to(next);
      index = last_index_ + 1;
    }
    if (last_index_ >= 0 && index > last_index_ + 1) stats_.skipped_stale += static_cast<std::uint64_t>(index - last_index_ - 1);
    last_index_ = index;
    if (drop_pending_ == 0) break;
    // A lost frame: it existed (its sequence number is gone) but never reaches the host.
    --drop_pending_;
    ++sequence_;
    ++stats_.dropped;
  }
  // The image shows the head and the world at its mid-exposure instant, which is past by now.
  const hal::TimePoint mid = mid_exposure(index);
  const double head = head_angle_at_(mid);
  const std::uint32_t stride = config_.width * 2;
  world_.set_look_back(clock_.now() - mid);
  const auto rendered = world_.render(unit_, head, buffer_, hal::PixelFormat::uyvy, stride, rng_);
  world_.set_look_back({});
  SWARMLOC_TRY(rendered);
  ++stats_.frames;
  hal::FrameView f;
  f.data = buffer_;
  f.format = hal::PixelFormat::uyvy;
  f.width = config_.width;
  f.height = config_.height;
  f.stride = stride;
  f.timestamp = delivered(index);  // uvcvideo: the host's time at the first payload
  f.timestamp_source = hal::TimestampSource::start_of_exposure;  // what uvc_queue_init claims
  f.sequence = ++sequence_;
  return f;
}

hal::Status SimCamera::set_control(hal::VideoControl control, std::int32_t value) {
  if (unplugged_) return hal::make_error(ErrorKind::disconnected, describe() + ": unplugged");
  const auto i = static_cast<std::size_t>(control);
  if (i >= controls_.size()) return hal::make_error(ErrorKind::unsupported, describe() + ": no such control");
  if (control == hal::VideoControl::exposure_absolute) {
    if (value < 1) return hal::make_error(ErrorKind::invalid_argument, describe() + ": exposure below 100 us");
    timing_.exposure_ms = value / 10.0;
  }
  controls_[i] = value;
  return {};
}

hal::Result<std::int32_t> SimCamera::get_control(hal::VideoControl control) {
  if (unplugged_) return hal::make_error(ErrorKind::disconnected, describe() + ": unplugged");
  const auto i = static_cast<std::size_t>(control);
  if (i >= controls_.size()) return hal::make_error(ErrorKind::unsupported, describe() + ": no such control");
  return controls_[i];
}

// ---- LiDAR seam -----------------------------------------------------------------------------

hal::Status WorldLidarBus::transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                                    std::span<std::uint8_t> read, hal::Duration timeout, hal::I2cFraming framing) {
  if (write.size() == 2 && write[0] == lidar::reg::ACQ_COMMAND &&
      (write[1] == lidar::reg::kCmdMeasureNoCorrection || write[1] == lidar::reg::kCmdMeasureWithCorrection))
    on_acquire_();
  return inner_.transfer(addr7, write, read, timeout, framing);
}

// ---- one unit -------------------------------------------------------------------------------

SimUnitDevices::SimUnitDevices(sim::World& world, const sim::UnitSpec& spec, double exposure_ms, std::uint64_t seed,
                               hal::ManualClock* clock)
    : world_(world),
      clock_(clock ? *clock : world.clock()),
      id_(spec.id),
      zero_step_(spec.noise.servo_zero_step),
      noise_(spec.noise),
      rng_(seed),
      servo_twin_(&sim_bus_.add(1)),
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
  servo_ = std::make_unique<dxl::Xl430>(*bus_, 1, dxl::AngleMap(zero_step_));

  i2c_.set_logging(false);  // a long run would otherwise keep every transfer
  i2c_.attach(lidar_twin_);
  lidar_twin_.set_unit_model({noise_.lidar.k, noise_.lidar.b, noise_.lidar.sigma_cm});
  lidar_twin_.follow_power_line(power_);
  lidar_bus_ = std::make_unique<WorldLidarBus>(i2c_, [this] { on_acquire(); });
  lidar_ = std::make_unique<lidar::LidarLiteV3>(*lidar_bus_, clock_, lidar::LidarConfig{}, &power_);
  SimCamera::Timing timing{exposure_ms, spec.noise.camera_latency_ms, spec.noise.camera_latency_jitter_ms};
  camera_ = std::make_unique<SimCamera>(world, clock_, id_, [this](hal::TimePoint t) { return head_angle_at(t); }, timing,
                                        seed ^ 0xca3e7a);
}

runtime::UnitDevices SimUnitDevices::attach(const runtime::UnitConfig& config) {
  session_.reset();
  camera::VideoFactory open_node = [this]() -> hal::Result<std::unique_ptr<hal::VideoSource>> {
    if (camera_->unplugged()) return hal::make_error(ErrorKind::not_found, camera_->describe() + ": no such device (unplugged)");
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
  if (!head_history_.empty() && head_history_.back().first == now) head_history_.back().second = angle;
  else head_history_.emplace_back(now, angle);
  while (head_history_.size() > 2 && now - head_history_.front().first > std::chrono::seconds(1)) head_history_.pop_front();
  return geometry::wrap_angle(angle);
}

double SimUnitDevices::head_angle_at(hal::TimePoint t) {
  const double now_angle = sync_head();
  const auto after = std::lower_bound(head_history_.begin(), head_history_.end(), t,
                                      [](const auto& s, hal::TimePoint x) { return s.first < x; });
  if (after == head_history_.end()) return now_angle;
  if (after == head_history_.begin() || after->first == t) return geometry::wrap_angle(after->second);
  const auto& [t1, a1] = *after;
  const auto& [t0, a0] = *std::prev(after);
  const double w = std::chrono::duration<double>(t - t0).count() / std::chrono::duration<double>(t1 - t0).count();
  return geometry::wrap_angle(a0 + w * (a1 - a0));
}

void SimUnitDevices::on_acquire() {
  // World time, not this unit's clock: every unit keeps its own (hours apart, ppm off), and
  // whether two LiDARs fire together is a fact of the world.
  const double now_s = world_.time_s();
  const double head = sync_head();
  for (auto* p : peers_)
    (void)world_.set_lidar_firing(p->id(), p->last_fire_s() && now_s - *p->last_fire_s() < kFiringWindowS);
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
  lidar_twin_.set_true_range_mm(std::clamp(range, lidar::sim::LidarLiteV3Sim::kMinRangeMm, lidar::sim::LidarLiteV3Sim::kMaxRangeMm));
}

}  // namespace swarmloc::harness
