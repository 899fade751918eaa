// A HID device double: every output report written is handed to a responder callback, which
// queues the input reports the "device" answers with (the MCP2221A answers each 64-byte
// command with one 64-byte report; a See3CAM answers its extension commands the same way).
// Tests inspect the written reports and inject faults (lost reply, disconnect, write error).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "swarmloc/hal/usb.hpp"

namespace swarmloc::hal::mock {

using HidReport = std::vector<std::uint8_t>;

// Returns the reports the device sends back for one output report (usually exactly one;
// none models a command the device ignores).
using HidResponder = std::function<std::vector<HidReport>(std::span<const std::uint8_t> report)>;

class MockHidDevice final : public HidDevice {
 public:
  explicit MockHidDevice(HidResponder responder, std::string name = "mock-hid");

  Status write(std::span<const std::uint8_t> report) override;
  // Returns the oldest queued input report (truncated to report.size()), or timeout when
  // none is queued: a mock cannot wait for a reply that no write will ever produce.
  Result<std::size_t> read(std::span<std::uint8_t> report, Duration timeout) override;
  [[nodiscard]] std::string describe() const override { return name_; }

  // --- test face ---
  [[nodiscard]] std::vector<HidReport> written() const;
  void clear_written();
  // Queues an unsolicited input report (a stale reply left over from an earlier command).
  void queue_input(HidReport report);
  [[nodiscard]] std::size_t pending_inputs() const;
  // The next `count` writes are accepted but their replies are lost.
  void drop_replies(std::size_t count);
  // From now on every write and read fails with `disconnected` (cable pulled).
  void disconnect();
  // The next write fails with an io error (EPIPE from hidraw).
  void fail_next_write();
  void set_responder(HidResponder responder);
  // Long benchmark runs turn the record of written reports off (it grows forever).
  void set_logging(bool on);

 private:
  mutable std::mutex mutex_;
  HidResponder responder_;
  std::string name_;
  std::vector<HidReport> written_;
  std::deque<HidReport> inputs_;
  std::size_t drop_replies_ = 0;
  bool disconnected_ = false;
  bool fail_next_write_ = false;
  bool logging_ = true;
};

// An enumerator over a fixed set of mock devices; open() calls the factory registered for
// the path (so each open gets a fresh device, as with a real hidraw node).
class MockHidEnumerator final : public HidEnumerator {
 public:
  using Factory = std::function<std::unique_ptr<HidDevice>()>;
  void add(HidDeviceInfo info, Factory factory);

  Result<std::vector<HidDeviceInfo>> list(std::uint16_t vid, std::uint16_t pid) override;
  Result<std::unique_ptr<HidDevice>> open(const HidDeviceInfo& info) override;

 private:
  struct Entry {
    HidDeviceInfo info;
    Factory factory;
  };
  std::vector<Entry> entries_;
};

}  // namespace swarmloc::hal::mock
