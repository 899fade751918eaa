// Fault injection through the whole simulated stack. A FaultInjector holds a
// schedule of sim::FaultSpec and, as the harness steps simulated time, applies each at its
// time to the unit's simulated device (the XL430 twin's reply faults and hardware errors, the
// LIDAR-Lite twin's lock-up and NACK storms, the camera twin's lost frames and unplug), or
// restarts the unit's runtime. It then watches the unit until it publishes a measurement
// again from an image taken after the fault ended, and records how it got there (the counters
// of the recovery mechanism) and what the fault cost (images left without a measurement,
// sequence gaps and duplicates at the base station).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/sim/faults.hpp"

namespace swarmloc::harness {

class Harness;

struct FaultRecord {
  sim::FaultSpec spec;
  bool injected = false;
  double injected_s = 0;  // simulated time it was applied
  double ended_s = 0;     // the fault itself over (injected + duration for unplug / NACK storm)
  std::optional<double> recovered_s;  // first measurement published from an image after ended_s
  // Image times the unit had to drop between injection and recovery (no valid LiDAR/encoder
  // data at them): what the fault destroyed before it became a measurement.
  std::uint64_t images_dropped = 0;
  std::uint64_t published_before = 0;  // the unit's measurements before the fault
  std::uint64_t base_missing = 0;      // sequence gaps the base saw open up, injection..recovery
  std::uint64_t base_duplicates = 0;
  std::string mechanism;  // what recovered it, with counters ("bus: 3 retries ...")
  [[nodiscard]] std::optional<double> recovery_s() const {
    return recovered_s ? std::optional<double>(*recovered_s - injected_s) : std::nullopt;
  }
};

// {"kind", "device", "unit", "at_s", "injected_s", "recovered_s", "recovery_s",
//  "images_dropped", "base_missing", "base_duplicates", "mechanism"} per record.
std::string faults_json(const std::vector<FaultRecord>& records);

class FaultInjector {
 public:
  explicit FaultInjector(std::vector<sim::FaultSpec> faults);

  // Applies every action due at the world's time (injections, ends of timed faults). Called by
  // Harness::run_until before the units step.
  hal::Status on_step(Harness& h);
  // Checks the units of injected faults for recovery; called after the base station stepped,
  // so "recovered" means a measurement from after the fault has reached the base.
  void watch(Harness& h);
  // When the next action is due (hal::TimePoint::max() when none).
  [[nodiscard]] hal::TimePoint next_due(Harness& h) const;
  [[nodiscard]] const std::vector<FaultRecord>& records() const { return records_; }
  [[nodiscard]] bool all_recovered() const;

 private:
  struct Counters {  // the recovery mechanisms' counters at injection
    std::uint64_t bus_retries = 0, bus_timeouts = 0, bus_corrupt = 0, bus_stray = 0,
                  bus_drained = 0;
    std::uint64_t servo_reboots = 0, runtime_recoveries = 0, lidar_recoveries = 0,
                  lidar_failures = 0;
    std::uint64_t camera_dropped = 0, camera_restarts = 0, camera_reopens = 0, frame_timeouts = 0;
    std::uint64_t dropped = 0, base_missing = 0, base_duplicates = 0, base_restarts = 0;
    std::uint64_t epoch = 0;
  };
  hal::Status inject(Harness& h, FaultRecord& r);
  void end(Harness& h, FaultRecord& r);
  static Counters counters(Harness& h, const std::string& unit);
  static std::string mechanism(const FaultRecord& r, const Counters& before, const Counters& after);

  std::vector<FaultRecord> records_;
  std::vector<Counters> at_injection_;
  std::vector<bool> ended_;
};

}  // namespace swarmloc::harness
