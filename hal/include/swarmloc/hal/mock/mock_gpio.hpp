// A mock GPIO output line: records every change with a Clock timestamp and tells a listener
// (a simulated device) when the resulting electrical level changes, so a simulated
// LIDAR-Lite sees its POWER_EN line go low and high.
#pragma once

#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/gpio.hpp"

namespace swarmloc::hal::mock {

enum class LineDrive : std::uint8_t { driven_low, driven_high, released };
enum class LinePull : std::uint8_t { none, up, down };

struct GpioEdge {
  TimePoint time{};
  LineDrive drive = LineDrive::released;
  bool level = false;  // the electrical level after the change (pull applied when released)
};

class MockGpioLine final : public GpioLine {
 public:
  // `pull` is what decides the level of a released line: the LIDAR-Lite's POWER_EN has an
  // internal 100 kΩ pull-up, so the default here is up. A floating line (pull none) reads low.
  explicit MockGpioLine(Clock& clock, std::string name = "mock-gpio", bool active_low = false,
                        LinePull pull = LinePull::up);

  Status set_active(bool active) override;
  Status release() override;
  [[nodiscard]] std::string describe() const override { return name_; }

  // --- test face ---
  [[nodiscard]] bool level() const;
  [[nodiscard]] LineDrive drive() const;
  [[nodiscard]] std::vector<GpioEdge> edges() const;  // every call, incl. ones that kept the level
  void clear_edges();
  // Called with the new level whenever the level changes (not for no-op calls). The listener
  // runs without the line's lock held.
  using Listener = std::function<void(bool level, TimePoint when)>;
  void set_listener(Listener listener);
  // The next `count` calls fail with an io error (the line request was revoked).
  void fail_next(std::size_t count = 1);

 private:
  Status apply(LineDrive drive);
  [[nodiscard]] bool level_of(LineDrive d) const;

  mutable std::mutex mutex_;
  Clock& clock_;
  std::string name_;
  bool active_low_;
  LinePull pull_;
  LineDrive drive_ = LineDrive::released;
  std::vector<GpioEdge> edges_;
  Listener listener_;
  std::size_t fail_next_ = 0;
};

}  // namespace swarmloc::hal::mock
