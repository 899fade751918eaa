#include "swarmloc/harness/fault_injector.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>

#include "swarmloc/harness/harness.hpp"

namespace swarmloc::harness {

namespace {

using sim::FaultType;

double seconds(hal::Duration d) {
  return std::chrono::duration<double>(d).count();
}

// Measurement headers carry clock seconds; faults are written in world seconds.
double clock_offset_s(Harness& h) {
  return seconds(h.world().clock().now().time_since_epoch()) - h.world().time_s();
}

// Rounded up: truncated, a fault due a fraction of a nanosecond after the world's time (1.0 s
// read back as 0.9999999999) would be due "now" for ever, and the harness would never advance.
hal::TimePoint at(Harness& h, double world_s) {
  return h.world().clock().now() + std::chrono::ceil<hal::Duration>(
                                       std::chrono::duration<double>(world_s - h.world().time_s()));
}

}  // namespace

std::string faults_json(const std::vector<FaultRecord>& records) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : records) {
    nlohmann::json j;
    j["device"] = std::string(sim::to_string(sim::device_of(r.spec.type)));
    j["kind"] = std::string(sim::kind_name(r.spec.type));
    j["unit"] = r.spec.unit;
    j["at_s"] = r.spec.at_s;
    j["injected"] = r.injected;
    if (r.injected) j["injected_s"] = r.injected_s;
    if (r.recovered_s) {
      j["recovered_s"] = *r.recovered_s;
      j["recovery_s"] = *r.recovery_s();
    } else {
      j["recovered_s"] = nullptr;
    }
    j["images_dropped"] = r.images_dropped;
    j["base_missing"] = r.base_missing;
    j["base_duplicates"] = r.base_duplicates;
    j["mechanism"] = r.mechanism;
    a.push_back(std::move(j));
  }
  return a.dump();
}

FaultInjector::FaultInjector(std::vector<sim::FaultSpec> faults) {
  for (auto& f : faults) {
    FaultRecord r;
    r.spec = std::move(f);
    records_.push_back(std::move(r));
  }
  at_injection_.resize(records_.size());
  ended_.assign(records_.size(), false);
}

FaultInjector::Counters FaultInjector::counters(Harness& h, const std::string& unit) {
  Counters c;
  auto& d = h.devices(unit);
  const auto bus = d.servo_bus().stats();
  c.bus_retries = bus.retries;
  c.bus_timeouts = bus.timeouts;
  c.bus_corrupt = bus.corrupt_replies;
  c.bus_stray = bus.stray_packets;
  c.bus_drained = bus.drained_bytes;
  const auto& rt = h.runtime(unit);
  c.servo_reboots = rt.stats().servo_reboots;
  c.runtime_recoveries = rt.stats().recoveries;
  c.dropped = rt.stats().measurements_dropped;
  c.epoch = rt.epoch();
  const auto ls = d.lidar().stats();
  c.lidar_recoveries = ls.recoveries;
  c.lidar_failures = ls.failures;
  c.camera_dropped = d.camera().stats().dropped;
  c.camera_restarts = d.camera().stats().stream_restarts;
  c.camera_reopens = d.session() ? d.session()->stats().timeout_reopens : 0;
  c.frame_timeouts = rt.stats().frame_timeouts;
  const auto seq = h.base().sequences().stats(unit, transport::MessageKind::measurement);
  c.base_missing = seq.missing + seq.abandoned;
  c.base_duplicates = seq.duplicates;
  c.base_restarts = seq.restarts;
  return c;
}

std::string FaultInjector::mechanism(const FaultRecord& r, const Counters& b, const Counters& a) {
  switch (r.spec.type) {
    case FaultType::dxl_drop:
    case FaultType::dxl_corrupt:
    case FaultType::dxl_corrupt_length:
    case FaultType::dxl_garbage:
    case FaultType::dxl_late:
      return fmt::format(
          "bus: {} retries ({} timeouts, {} corrupt, {} stray, {} bytes drained); unit recoveries "
          "{}",
          a.bus_retries - b.bus_retries, a.bus_timeouts - b.bus_timeouts,
          a.bus_corrupt - b.bus_corrupt, a.bus_stray - b.bus_stray, a.bus_drained - b.bus_drained,
          a.runtime_recoveries - b.runtime_recoveries);
    case FaultType::dxl_overload:
    case FaultType::dxl_overheat:
      return fmt::format(
          "alert bit -> error -> REBOOT, config re-applied: {} servo reboots, {} unit recoveries",
          a.servo_reboots - b.servo_reboots, a.runtime_recoveries - b.runtime_recoveries);
    case FaultType::lidar_hang:
    case FaultType::lidar_nack_every:
    case FaultType::lidar_stuck_busy:
      return fmt::format("driver: {} failed reads, {} POWER_EN power cycles",
                         a.lidar_failures - b.lidar_failures,
                         a.lidar_recoveries - b.lidar_recoveries);
    case FaultType::camera_drop:
      return fmt::format("{} frames lost (sequence gap), detector continued on the next",
                         a.camera_dropped - b.camera_dropped);
    case FaultType::camera_unplug:
      return fmt::format("error -> camera restarted once back: {} unit recoveries",
                         a.runtime_recoveries - b.runtime_recoveries);
    case FaultType::camera_queue_error:
      return fmt::format(
          "EIO -> streaming restarted in place: {} stream restarts, {} unit recoveries",
          a.camera_restarts - b.camera_restarts, a.runtime_recoveries - b.runtime_recoveries);
    case FaultType::camera_stall:
      return fmt::format(
          "no frames -> camera session reopened the device after {} timeouts: {} reopens, {} unit "
          "recoveries",
          a.frame_timeouts - b.frame_timeouts, a.camera_reopens - b.camera_reopens,
          a.runtime_recoveries - b.runtime_recoveries);
    case FaultType::process_restart:
      return fmt::format("new runtime, epoch {} -> {}; base saw {} restart(s)", b.epoch, a.epoch,
                         a.base_restarts - b.base_restarts);
  }
  return "";
}

hal::Status FaultInjector::inject(Harness& h, FaultRecord& r) {
  auto& d = h.devices(r.spec.unit);
  const int n = r.spec.count;
  auto dxl_fault = [&](dxl::sim::FaultKind k) {
    dxl::sim::Fault f;
    f.kind = k;
    f.count = n;
    f.delay = std::chrono::duration_cast<hal::Duration>(
        std::chrono::duration<double, std::milli>(r.spec.delay_ms));
    d.servo_twin().inject(f);
  };
  switch (r.spec.type) {
    case FaultType::dxl_drop:
      dxl_fault(dxl::sim::FaultKind::drop);
      break;
    case FaultType::dxl_corrupt:
      dxl_fault(dxl::sim::FaultKind::corrupt);
      break;
    case FaultType::dxl_corrupt_length:
      dxl_fault(dxl::sim::FaultKind::corrupt_length);
      break;
    case FaultType::dxl_garbage:
      dxl_fault(dxl::sim::FaultKind::garbage);
      break;
    case FaultType::dxl_late:
      dxl_fault(dxl::sim::FaultKind::late);
      break;
    case FaultType::dxl_overload:
      d.servo_twin().inject_hardware_error(dxl::hw_error::overload);
      break;
    case FaultType::dxl_overheat:
      d.servo_twin().inject_hardware_error(dxl::hw_error::overheating);
      break;
    case FaultType::lidar_hang:
      d.lidar_twin().inject({lidar::sim::FaultKind::hang_after, 0});
      break;
    case FaultType::lidar_nack_every:
      d.lidar_twin().inject(
          {lidar::sim::FaultKind::nack_every, static_cast<std::uint64_t>(r.spec.every)});
      break;
    case FaultType::lidar_stuck_busy:
      d.lidar_twin().inject({lidar::sim::FaultKind::stuck_busy, 0});
      break;
    case FaultType::camera_drop:
      d.camera().drop_next(static_cast<std::uint32_t>(n));
      break;
    case FaultType::camera_unplug:
      d.camera().disconnect();
      break;
    case FaultType::camera_queue_error:
      d.camera().queue_error();
      break;
    case FaultType::camera_stall:
      d.camera().stall();
      break;
    case FaultType::process_restart:
      SWARMLOC_TRY(h.restart_unit(r.spec.unit));
      break;
  }
  return {};
}

void FaultInjector::end(Harness& h, FaultRecord& r) {
  auto& d = h.devices(r.spec.unit);
  if (r.spec.type == FaultType::camera_unplug) d.camera().reconnect();
  // The twin has no per-fault removal: this also disarms a hang/stuck-busy injected meanwhile.
  if (r.spec.type == FaultType::lidar_nack_every) d.lidar_twin().clear_faults();
}

hal::Status FaultInjector::on_step(Harness& h) {
  const double now = h.world().time_s();
  for (std::size_t i = 0; i < records_.size(); ++i) {
    FaultRecord& r = records_[i];
    if (!r.injected && now >= r.spec.at_s) {
      at_injection_[i] = counters(h, r.spec.unit);
      r.published_before = h.runtime(r.spec.unit).stats().measurements;
      if (auto s = inject(h, r); !s)
        return std::move(s).error().with_context(
            fmt::format("{}: injecting {} {}", r.spec.origin,
                        sim::to_string(sim::device_of(r.spec.type)), sim::kind_name(r.spec.type)));
      r.injected = true;
      r.injected_s = now;
      r.ended_s = now + r.spec.duration_s;
      if (r.spec.duration_s <= 0) ended_[i] = true;
    }
    if (r.injected && !ended_[i] && now >= r.ended_s) {
      end(h, r);
      ended_[i] = true;
    }
  }
  return {};
}

void FaultInjector::watch(Harness& h) {
  const double now = h.world().time_s();
  for (std::size_t i = 0; i < records_.size(); ++i) {
    FaultRecord& r = records_[i];
    if (r.injected && ended_[i] && !r.recovered_s) {
      // Recovered: active again and a measurement published from an image taken after the
      // fault ended (so nothing from before it counts).
      const auto& rt = h.runtime(r.spec.unit);
      const auto& last = rt.last_measurement();
      const bool fresh = last && rt.epoch() == last->header.epoch &&
                         last->header.t - clock_offset_s(h) >= r.ended_s;
      // A restarted process has recovered once the base accepts its new epoch: its first
      // measurement may be published a network delay before the base reads it.
      const bool published = r.spec.type == FaultType::process_restart
                                 ? h.base().sequences()
                                           .stats(r.spec.unit, transport::MessageKind::measurement)
                                           .restarts > at_injection_[i].base_restarts
                                 : rt.stats().measurements > r.published_before;
      if (rt.state() == runtime::State::active && fresh && published) {
        r.recovered_s = now;
        const Counters a = counters(h, r.spec.unit);
        const Counters& b = at_injection_[i];
        r.images_dropped =
            r.spec.type == FaultType::process_restart ? a.dropped : a.dropped - b.dropped;
        r.base_missing = a.base_missing - b.base_missing;
        r.base_duplicates = a.base_duplicates - b.base_duplicates;
        r.mechanism = mechanism(r, b, a);
      }
    }
  }
}

hal::TimePoint FaultInjector::next_due(Harness& h) const {
  hal::TimePoint next = hal::TimePoint::max();
  for (std::size_t i = 0; i < records_.size(); ++i) {
    const FaultRecord& r = records_[i];
    if (!r.injected)
      next = std::min(next, at(h, r.spec.at_s));
    else if (!ended_[i])
      next = std::min(next, at(h, r.ended_s));
  }
  return next;
}

bool FaultInjector::all_recovered() const {
  for (const auto& r : records_)
    if (!r.recovered_s) return false;
  return true;
}

}  // namespace swarmloc::harness
