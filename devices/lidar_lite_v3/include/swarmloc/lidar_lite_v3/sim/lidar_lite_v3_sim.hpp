// A register-level LIDAR-Lite v3 on the mock I2C bus. Bus face: the register map, STOP-only
// framing, busy time per acquisition taken from the Clock, address change by serial number,
// NACK while powered off or starting up. Test face: truth (set_true_range_mm), the per-unit
// model d_M[cm] = k·d[mm] + b + N(0, σ(d)²) (thesis §3.4.2.1), faults, power.
// It knows nothing of any world model: the world simulator feeds it ranges.
#pragma once

#include <cstdint>
#include <mutex>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/interpolated_table.hpp"
#include "swarmloc/hal/mock/mock_gpio.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"

namespace swarmloc::lidar::sim {

// The per-unit measurement model of thesis §3.4.2.1, as plain data its owner fills in (the
// simulator harness and `swarmloc lidar --sim` take it from the unit's characterization file):
// the twin owns no unit's physics.
struct UnitModel {
  double k = 0.1;  // cm per mm
  double b = 0.0;  // cm
  // σ [cm] by true distance [mm]; linearly interpolated, held at the ends.
  hal::InterpolatedTable sigma_cm{0.0};

  [[nodiscard]] double sigma_at(double true_mm) const { return sigma_cm.at(true_mm); }
};

enum class FaultKind : std::uint8_t {
  nack_every,  // every n-th transaction (write or read phase) is NACKed
  hang_after,  // after n more acquisitions the unit stops answering until power-cycled
  stuck_busy,  // from the next acquisition on the busy bit never clears (until reset/power)
};

struct Fault {
  FaultKind kind = FaultKind::nack_every;
  std::uint64_t n = 1;
};

struct SimStats {
  std::uint64_t acquisitions = 0;
  std::uint64_t bias_corrections = 0;
  std::uint64_t power_ups = 0;
  std::uint64_t resets = 0;
  std::uint64_t repeated_start_reads = 0;  // reads that followed a repeated START (answered 0s)
  std::uint64_t nacks = 0;
};

class LidarLiteV3Sim final : public hal::mock::RegisterFileTarget {
 public:
  explicit LidarLiteV3Sim(hal::Clock& clock, std::uint16_t serial = 0x5a17, std::uint64_t seed = 1);

  // --- bus face ---
  [[nodiscard]] bool acknowledges(std::uint8_t addr7) const override;
  hal::Status on_write(std::uint8_t addr7, std::span<const std::uint8_t> bytes, bool stop) override;
  hal::Status on_read(std::uint8_t addr7, std::span<std::uint8_t> out,
                      bool after_repeated_start) override;

  // --- test face ---
  void set_true_range_mm(double mm);
  void set_unit_model(UnitModel model);
  // Probability that an acquisition is a weak return (reads 1 cm, STATUS invalid-signal).
  void set_weak_return_probability(double p);
  void inject(Fault fault);
  void clear_faults();
  // Powered by default; power-up takes the start-up time (~22 ms) before the unit answers.
  void set_powered(bool on);
  [[nodiscard]] bool powered() const;
  // Power follows the line's level from now on (POWER_EN: high = on, pull-up when released).
  void follow_power_line(hal::mock::MockGpioLine& line);
  [[nodiscard]] bool locked_up() const;
  [[nodiscard]] SimStats stats() const;
  [[nodiscard]] std::uint16_t serial() const { return serial_; }
  // Busy time of one acquisition with the current registers (the rate model).
  [[nodiscard]] hal::Duration acquisition_time(bool bias_correction) const;

  // Range limits of the v3: 5 cm minimum (PX4 LL40LS_MIN_DISTANCE), 40 m maximum.
  static constexpr double kMinRangeMm = 50.0;
  static constexpr double kMaxRangeMm = 40000.0;
  static constexpr hal::Duration kStartupTime = std::chrono::milliseconds{22};

 protected:
  hal::Status write_register(std::uint8_t r, std::uint8_t value) override;
  std::uint8_t read_register(std::uint8_t r) override;

 private:
  void load_defaults();
  void start_acquisition(bool bias_correction);
  void finish_acquisition_if_due();
  [[nodiscard]] bool starting_up() const;
  [[nodiscard]] hal::Duration acquisition_time_locked(bool bias_correction) const;
  hal::Status count_transaction();

  mutable std::mutex mutex_;
  hal::Clock& clock_;
  std::uint16_t serial_;
  std::mt19937_64 rng_;
  UnitModel model_;
  double true_range_mm_ = 2000.0;
  double weak_return_p_ = 0.0;

  bool powered_ = true;
  hal::TimePoint ready_at_{};  // NACKs until then (start-up after power-on or reset)
  bool busy_ = false;
  bool pending_bias_correction_ = false;
  double pending_range_mm_ = 0.0;
  hal::TimePoint busy_until_{};
  std::uint64_t since_correction_ = 0;
  std::uint16_t last_distance_cm_ = 0;
  bool secondary_unlocked_ = false;  // 0x1a accepted (serial matched)
  bool secondary_enabled_ = false;   // enabled through 0x1e
  std::uint8_t secondary_address_ = 0;
  bool default_disabled_ = false;

  std::vector<Fault> faults_;
  std::uint64_t transactions_ = 0;
  std::uint64_t hang_countdown_ = 0;
  bool hang_armed_ = false;
  bool locked_up_ = false;
  bool stuck_busy_ = false;
  bool stuck_busy_armed_ = false;
  SimStats stats_;
};

}  // namespace swarmloc::lidar::sim
