#include "swarmloc/hal/mock/mock_i2c.hpp"

#include <algorithm>
#include <limits>

#include "swarmloc/hal/hex.hpp"

namespace swarmloc::hal::mock {

std::string to_string(const I2cTransaction& t) {
  std::string s;
  const std::string a = hex_digits(t.addr7);
  if (!t.written.empty() || t.read_requested == 0) s += "W " + a + " " + hex_list(t.written);
  if (t.read_requested > 0) {
    if (!s.empty()) s += t.repeated_start ? " Sr " : " P ";
    std::vector<std::uint8_t> shown = t.read;
    if (t.error) shown.clear();
    s += "R " + a + " " +
         (t.error ? "(" + std::to_string(t.read_requested) + " bytes)" : hex_list(shown));
  }
  if (t.error) return s + " " + std::string(to_string(*t.error));
  return s + " P";
}

MockI2cBus::MockI2cBus(Clock& clock, std::string name) : clock_(clock), name_(std::move(name)) {}

void MockI2cBus::attach(std::uint8_t addr7, I2cTarget& target) {
  std::lock_guard lock(mutex_);
  targets_.push_back({addr7, &target});
}

void MockI2cBus::attach(I2cTarget& target) {
  std::lock_guard lock(mutex_);
  targets_.push_back({std::nullopt, &target});
}

void MockI2cBus::detach(I2cTarget& target) {
  std::lock_guard lock(mutex_);
  std::erase_if(targets_, [&](const Attached& a) { return a.target == &target; });
}

void MockI2cBus::inject(I2cBusFault fault) {
  std::lock_guard lock(mutex_);
  faults_.push_back(fault);
}

void MockI2cBus::clear_faults() {
  std::lock_guard lock(mutex_);
  faults_.clear();
}

std::vector<I2cTransaction> MockI2cBus::log() const {
  std::lock_guard lock(mutex_);
  return log_;
}

std::vector<std::string> MockI2cBus::log_strings() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> out;
  out.reserve(log_.size());
  for (const auto& t : log_) out.push_back(to_string(t));
  return out;
}

void MockI2cBus::clear_log() {
  std::lock_guard lock(mutex_);
  log_.clear();
}

std::optional<ErrorKind> MockI2cBus::take_fault(std::uint8_t addr7) {
  for (auto it = faults_.begin(); it != faults_.end(); ++it) {
    if (it->addr7 && *it->addr7 != addr7) continue;
    if (it->skip > 0) {
      --it->skip;
      continue;
    }
    const ErrorKind kind = it->kind;
    if (it->count != std::numeric_limits<std::size_t>::max() && --it->count == 0) faults_.erase(it);
    return kind;
  }
  return std::nullopt;
}

Result<I2cTarget*> MockI2cBus::route(std::uint8_t addr7) {
  I2cTarget* found = nullptr;
  for (const auto& a : targets_) {
    if (a.addr7 && *a.addr7 != addr7) continue;
    if (!a.target->acknowledges(addr7)) continue;
    // Two devices acknowledging one address corrupt each other's data on a real bus; the
    // mock refuses instead of picking one.
    if (found != nullptr && found != a.target)
      return make_error(ErrorKind::protocol, "two targets answer address " + hex_byte(addr7) +
                                                 " on mock bus '" + name_ + "'");
    found = a.target;
  }
  if (found == nullptr)
    return make_error(ErrorKind::nack, "no target acknowledges address " + hex_byte(addr7) +
                                           " on mock bus '" + name_ + "'");
  return found;
}

Status MockI2cBus::do_transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                               std::span<std::uint8_t> read, bool repeated_start,
                               I2cTransaction& entry) {
  if (auto fault = take_fault(addr7))
    return make_error(*fault, "injected " + std::string(to_string(*fault)) + " on mock bus '" +
                                  name_ + "' (address " + hex_byte(addr7) + ")");
  SWARMLOC_TRY_ASSIGN(I2cTarget * target, route(addr7));
  if (!write.empty()) SWARMLOC_TRY(target->on_write(addr7, write, !repeated_start));
  if (!read.empty()) {
    if (!repeated_start) {
      // A new transaction: the target must acknowledge its address again (it may have
      // locked up or changed address in between).
      SWARMLOC_TRY_ASSIGN(target, route(addr7));
    }
    SWARMLOC_TRY(target->on_read(addr7, read, repeated_start));
    entry.read.assign(read.begin(), read.end());
  }
  return {};
}

Status MockI2cBus::transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                            std::span<std::uint8_t> read, Duration timeout, I2cFraming framing) {
  if (addr7 > 0x7f)
    return make_error(ErrorKind::invalid_argument,
                      "I2C address " + hex_byte(addr7) + " is not 7-bit");
  if (timeout <= Duration::zero())
    return make_error(ErrorKind::invalid_argument, "I2C transfer timeout must be positive");
  const bool repeated_start =
      framing == I2cFraming::repeated_start && !write.empty() && !read.empty();
  Status result;
  I2cTransaction entry;
  {
    std::lock_guard lock(mutex_);
    ++transfers_;
    entry.time = clock_.now();
    entry.addr7 = addr7;
    entry.written.assign(write.begin(), write.end());
    entry.read_requested = read.size();
    entry.repeated_start = repeated_start;
    result = do_transfer(addr7, write, read, repeated_start, entry);
    if (!result) {
      entry.error = result.error().kind;
      entry.read.clear();
      std::fill(read.begin(), read.end(), std::uint8_t{0});
    }
    if (logging_) log_.push_back(std::move(entry));
  }
  if (bus_speed_hz_ > 0) {
    // START + address byte per phase, 9 clocks per byte (8 data + ACK), STOP.
    const std::size_t phases = (write.empty() ? 0 : 1) + (read.empty() ? 0 : 1);
    const std::size_t bits =
        (std::max<std::size_t>(phases, 1) * (9 + 2)) + 9 * (write.size() + read.size());
    clock_.sleep_for(Duration{static_cast<Duration::rep>(bits * 1'000'000'000ULL / bus_speed_hz_)});
  }
  return result;
}

// ---------------------------------------------------------------------------------------

RegisterFileTarget::RegisterFileTarget(std::uint8_t addr7, AutoIncrement mode)
    : address_(addr7), mode_(mode) {
  writable_.fill(true);
}

std::uint8_t RegisterFileTarget::resolve(std::uint8_t pointer_byte, bool& increment) const {
  switch (mode_) {
    case AutoIncrement::always:
      increment = true;
      return pointer_byte;
    case AutoIncrement::never:
      increment = false;
      return pointer_byte;
    case AutoIncrement::msb_flag:
      increment = (pointer_byte & 0x80U) != 0;
      return static_cast<std::uint8_t>(pointer_byte & 0x7fU);
  }
  increment = false;
  return pointer_byte;
}

Status RegisterFileTarget::on_write(std::uint8_t /*addr7*/, std::span<const std::uint8_t> bytes,
                                    bool /*stop*/) {
  if (bytes.empty()) return {};
  pointer_ = resolve(bytes[0], increment_);
  on_pointer(bytes[0]);
  for (std::size_t i = 1; i < bytes.size(); ++i) {
    if (writable_[pointer_]) {
      SWARMLOC_TRY(write_register(pointer_, bytes[i]));
    } else {
      ++ignored_writes_;
    }
    if (increment_) ++pointer_;
  }
  return {};
}

Status RegisterFileTarget::on_read(std::uint8_t /*addr7*/, std::span<std::uint8_t> out,
                                   bool /*after_repeated_start*/) {
  for (auto& b : out) {
    b = read_register(pointer_);
    if (increment_) ++pointer_;
  }
  return {};
}

Status RegisterFileTarget::write_register(std::uint8_t r, std::uint8_t value) {
  regs_[r] = value;
  return {};
}

std::uint8_t RegisterFileTarget::read_register(std::uint8_t r) {
  return regs_[r];
}

}  // namespace swarmloc::hal::mock
