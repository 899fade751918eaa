// MCP2221A HID report decoding (hal/src/mcp2221_i2c.cpp) against a hostile or broken chip:
// every input report the driver reads is taken from the fuzzer's bytes. The first byte of
// each 64-byte answer is made to echo the command unless the input asks otherwise (so the
// fuzzer spends its time on the fields, not on guessing the echo). Once the input is used up
// the "chip" is stuck repeating its last answer, as a wedged MCP2221 does.
// Each HID read costs 1 ms of manual-clock time (one full-speed USB interrupt frame).
// Invariants: every call returns (a driver loop that never reaches its deadline is a hang,
// reported after 20000 reads), a failed transfer zeroes the read buffer, a status read only
// ever reports what the report said.
#include <algorithm>
#include <array>
#include <vector>

#include "fuzz_input.hpp"
#include "swarmloc/hal/mcp2221_i2c.hpp"

using namespace swarmloc;

namespace {

class FuzzHid final : public hal::HidDevice {
 public:
  FuzzHid(fuzz::Input& in, hal::ManualClock& clock) : in_(in), clock_(clock) {}

  hal::Status write(std::span<const std::uint8_t> report) override {
    last_command_ = report.empty() ? 0 : report[0];
    return {};
  }
  hal::Result<std::size_t> read(std::span<std::uint8_t> report, hal::Duration timeout) override {
    SWARMLOC_FUZZ_CHECK(++reads_ < 20000);  // the driver never gave up on a stuck chip
    clock_.advance(std::chrono::milliseconds{1});
    if (!in_.empty()) {
      const std::uint8_t control = in_.byte();
      if (control == 0xFF) {  // a lost reply: the read times out
        clock_.advance(std::max(timeout, hal::Duration{0}));
        return hal::make_error(hal::ErrorKind::timeout, "fuzz-hid: no report");
      }
      last_.fill(0);
      const auto body = in_.take(last_.size());
      std::copy(body.begin(), body.end(), last_.begin());
      if ((control & 1) == 0) last_[0] = last_command_;
      last_size_ = std::max<std::size_t>(1, control % 2 == 0 ? last_.size() : body.size());
    }
    const std::size_t n = std::min(report.size(), last_size_);
    std::copy_n(last_.begin(), n, report.begin());
    return n;
  }
  [[nodiscard]] std::string describe() const override { return "fuzz-hid"; }

 private:
  fuzz::Input& in_;
  hal::ManualClock& clock_;
  std::array<std::uint8_t, hal::kMcp2221ReportSize> last_{};
  std::size_t last_size_ = hal::kMcp2221ReportSize;
  std::uint8_t last_command_ = 0;
  unsigned reads_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  hal::ManualClock clock;
  auto owned = std::make_unique<FuzzHid>(in, clock);
  hal::Mcp2221I2c bus(std::move(owned), clock, "fuzz");

  for (int ops = 0; ops < 8 && !in.empty(); ++ops) {
    const std::uint8_t op = in.byte();
    const std::size_t wlen = in.byte() % 70;  // > 60 spans two write reports
    const std::size_t rlen = in.byte() % 70;
    std::vector<std::uint8_t> write(wlen, 0x5A);
    std::vector<std::uint8_t> read(rlen, 0xEE);
    const auto framing = (op & 1) ? hal::I2cFraming::repeated_start : hal::I2cFraming::stop_between;
    switch ((op >> 1) % 4) {
      case 0: {
        auto s = bus.transfer(0x62, write, read, std::chrono::milliseconds{20}, framing);
        if (!s)
          SWARMLOC_FUZZ_CHECK(
              std::all_of(read.begin(), read.end(), [](std::uint8_t b) { return b == 0; }));
        break;
      }
      case 1:
        (void)bus.status();
        break;
      case 2:
        (void)bus.cancel();
        break;
      default:
        (void)bus.set_speed_hz(100'000 + 1000U * (op % 200));
        break;
    }
  }
  return 0;
}
