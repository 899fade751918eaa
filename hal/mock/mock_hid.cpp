#include "swarmloc/hal/mock/mock_hid.hpp"

#include <algorithm>
#include <utility>

namespace swarmloc::hal::mock {

MockHidDevice::MockHidDevice(HidResponder responder, std::string name)
    : responder_(std::move(responder)), name_(std::move(name)) {}

Status MockHidDevice::write(std::span<const std::uint8_t> report) {
  HidResponder responder;
  {
    std::lock_guard lock(mutex_);
    if (disconnected_) return make_error(ErrorKind::disconnected, name_ + ": device disconnected");
    if (fail_next_write_) {
      fail_next_write_ = false;
      return make_error(ErrorKind::io, name_ + ": injected write failure");
    }
    if (logging_) written_.emplace_back(report.begin(), report.end());
    responder = responder_;
  }
  // The responder runs unlocked so it may itself inspect the device (written()).
  std::vector<HidReport> replies = responder ? responder(report) : std::vector<HidReport>{};
  std::lock_guard lock(mutex_);
  if (drop_replies_ > 0) {
    --drop_replies_;
    return {};
  }
  for (auto& r : replies) inputs_.push_back(std::move(r));
  return {};
}

Result<std::size_t> MockHidDevice::read(std::span<std::uint8_t> report, Duration timeout) {
  std::lock_guard lock(mutex_);
  if (disconnected_) return make_error(ErrorKind::disconnected, name_ + ": device disconnected");
  if (inputs_.empty())
    return make_error(
        ErrorKind::timeout,
        name_ + ": no input report within " +
            std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()) +
            " ms");
  HidReport r = std::move(inputs_.front());
  inputs_.pop_front();
  const std::size_t n = std::min(r.size(), report.size());
  std::copy_n(r.begin(), n, report.begin());
  return n;
}

std::vector<HidReport> MockHidDevice::written() const {
  std::lock_guard lock(mutex_);
  return written_;
}

void MockHidDevice::clear_written() {
  std::lock_guard lock(mutex_);
  written_.clear();
}

void MockHidDevice::queue_input(HidReport report) {
  std::lock_guard lock(mutex_);
  inputs_.push_back(std::move(report));
}

std::size_t MockHidDevice::pending_inputs() const {
  std::lock_guard lock(mutex_);
  return inputs_.size();
}

void MockHidDevice::drop_replies(std::size_t count) {
  std::lock_guard lock(mutex_);
  drop_replies_ = count;
}

void MockHidDevice::disconnect() {
  std::lock_guard lock(mutex_);
  disconnected_ = true;
}

void MockHidDevice::fail_next_write() {
  std::lock_guard lock(mutex_);
  fail_next_write_ = true;
}

void MockHidDevice::set_responder(HidResponder responder) {
  std::lock_guard lock(mutex_);
  responder_ = std::move(responder);
}

void MockHidDevice::set_logging(bool on) {
  std::lock_guard lock(mutex_);
  logging_ = on;
}

void MockHidEnumerator::add(HidDeviceInfo info, Factory factory) {
  entries_.push_back({std::move(info), std::move(factory)});
}

Result<std::vector<HidDeviceInfo>> MockHidEnumerator::list(std::uint16_t vid, std::uint16_t pid) {
  std::vector<HidDeviceInfo> out;
  for (const auto& e : entries_)
    if ((vid == 0 || e.info.vendor_id == vid) && (pid == 0 || e.info.product_id == pid))
      out.push_back(e.info);
  return out;
}

Result<std::unique_ptr<HidDevice>> MockHidEnumerator::open(const HidDeviceInfo& info) {
  for (const auto& e : entries_)
    if (e.info.path == info.path) return e.factory();
  return make_error(ErrorKind::not_found, "no mock HID device at '" + info.path + "'");
}

}  // namespace swarmloc::hal::mock
