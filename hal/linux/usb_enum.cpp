// libusb and hidapi backends of UsbEnumerator / HidEnumerator / HidDevice.
#include "swarmloc/hal/linux/usb_enum.hpp"

#include <hidapi/hidapi.h>
#include <libusb-1.0/libusb.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <climits>
#include <fstream>
#include <utility>

namespace swarmloc::hal::sys {

std::string usb_sysfs_name(std::uint8_t bus, std::span<const std::uint8_t> port_path) {
  if (port_path.empty()) return "usb" + std::to_string(bus);
  std::string s = std::to_string(bus) + "-";
  for (std::size_t i = 0; i < port_path.size(); ++i) {
    if (i > 0) s += '.';
    s += std::to_string(port_path[i]);
  }
  return s;
}

std::string utf8_from_wide(const wchar_t* text) {
  std::string out;
  if (text == nullptr) return out;
  for (; *text != L'\0'; ++text) {
    auto c = static_cast<std::uint32_t>(*text);
    if (c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) c = 0xFFFD;
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (c < 0x800) {
      out += static_cast<char>(0xC0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      out += static_cast<char>(0xE0 | (c >> 12));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (c >> 18));
      out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    }
  }
  return out;
}

std::vector<std::uint8_t> hid_output_buffer(std::span<const std::uint8_t> report) {
  std::vector<std::uint8_t> buf;
  buf.reserve(report.size() + 1);
  buf.push_back(0x00);
  buf.insert(buf.end(), report.begin(), report.end());
  return buf;
}

int hid_timeout_ms(Duration timeout) noexcept {
  if (timeout <= Duration::zero()) return 0;
  const auto ms = (timeout.count() + 999'999) / 1'000'000;
  return ms > INT_MAX ? INT_MAX : static_cast<int>(ms);
}

HidFailure classify_hid_error(std::string_view text) noexcept {
  const auto has = [text](std::string_view what) {
    return text.find(what) != std::string_view::npos;
  };
  // poll(2)/read(2) hit by a signal: strerror(EINTR).
  if (has("Interrupted system call")) return HidFailure::interrupted;
  // hidraw on unplug: poll reports POLLERR/POLLHUP ("device disconnected"), read returns EIO
  // or ENODEV, a write EPIPE/ESHUTDOWN.
  if (has("disconnect") || has("No such device") || has("Input/output error") ||
      has("Broken pipe") || has("shutdown"))
    return HidFailure::disconnected;
  return HidFailure::other;
}

namespace {

std::string read_sysfs_line(const std::string& file) {
  std::ifstream in(file);
  std::string s;
  if (in) std::getline(in, s);
  return s;
}

std::string libusb_text(int code) {
  return libusb_error_name(code);
}

class LibusbEnumerator final : public UsbEnumerator {
 public:
  explicit LibusbEnumerator(libusb_context* ctx) : ctx_(ctx) {}
  LibusbEnumerator(const LibusbEnumerator&) = delete;
  LibusbEnumerator& operator=(const LibusbEnumerator&) = delete;
  ~LibusbEnumerator() override { libusb_exit(ctx_); }

  Result<std::vector<UsbDeviceInfo>> list() override {
    libusb_device** devices = nullptr;
    const ssize_t n = libusb_get_device_list(ctx_, &devices);
    if (n < 0)
      return make_error(ErrorKind::io,
                        "libusb_get_device_list: " + libusb_text(static_cast<int>(n)));
    std::vector<UsbDeviceInfo> out;
    for (ssize_t i = 0; i < n; ++i) out.push_back(describe_device(devices[i]));
    libusb_free_device_list(devices, 1);
    return out;
  }

 private:
  static UsbDeviceInfo describe_device(libusb_device* dev) {
    UsbDeviceInfo info;
    libusb_device_descriptor desc{};
    if (libusb_get_device_descriptor(dev, &desc) == 0) {
      info.vendor_id = desc.idVendor;
      info.product_id = desc.idProduct;
    }
    info.bus = libusb_get_bus_number(dev);
    info.address = libusb_get_device_address(dev);
    info.role = std::string(known_usb_name(info.vendor_id, info.product_id));

    libusb_device_handle* h = nullptr;
    if (libusb_open(dev, &h) == 0) {
      info.manufacturer = string_descriptor(h, desc.iManufacturer);
      info.product = string_descriptor(h, desc.iProduct);
      info.serial = string_descriptor(h, desc.iSerialNumber);
      libusb_close(h);
    }
    if (info.manufacturer.empty() && info.product.empty() && info.serial.empty()) {
      // No usbfs write access: the kernel already read the strings, sysfs has them.
      std::array<std::uint8_t, 8> ports{};
      const int np = libusb_get_port_numbers(dev, ports.data(), static_cast<int>(ports.size()));
      if (np >= 0) {
        const std::string dir =
            "/sys/bus/usb/devices/" +
            usb_sysfs_name(info.bus, std::span(ports.data(), static_cast<std::size_t>(np))) + "/";
        info.manufacturer = read_sysfs_line(dir + "manufacturer");
        info.product = read_sysfs_line(dir + "product");
        info.serial = read_sysfs_line(dir + "serial");
      }
    }
    return info;
  }

  static std::string string_descriptor(libusb_device_handle* h, std::uint8_t index) {
    if (index == 0) return {};
    std::array<unsigned char, 256> buf{};
    const int n =
        libusb_get_string_descriptor_ascii(h, index, buf.data(), static_cast<int>(buf.size()));
    if (n <= 0) return {};
    return std::string(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n));
  }

  libusb_context* ctx_;
};

std::string hid_error_text(hid_device* dev) {
  std::string s = utf8_from_wide(hid_error(dev));
  return s.empty() ? "unknown hidapi error" : s;
}

class HidapiDevice final : public HidDevice {
 public:
  HidapiDevice(hid_device* dev, std::string path) : dev_(dev), path_(std::move(path)) {}
  HidapiDevice(const HidapiDevice&) = delete;
  HidapiDevice& operator=(const HidapiDevice&) = delete;
  ~HidapiDevice() override { hid_close(dev_); }

  Status write(std::span<const std::uint8_t> report) override {
    if (report.empty())
      return make_error(ErrorKind::invalid_argument, "empty HID report for " + path_);
    const auto buf = hid_output_buffer(report);
    const int n = hid_write(dev_, buf.data(), buf.size());
    if (n < 0) return failure("hid_write");
    if (static_cast<std::size_t>(n) != buf.size())
      return make_error(ErrorKind::io, "hid_write to " + path_ + " sent " + std::to_string(n) +
                                           " of " + std::to_string(buf.size()) + " bytes");
    return {};
  }

  Result<std::size_t> read(std::span<std::uint8_t> report, Duration timeout) override {
    if (report.empty())
      return make_error(ErrorKind::invalid_argument, "empty HID read buffer for " + path_);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<Duration>(deadline - std::chrono::steady_clock::now());
      const int n = hid_read_timeout(dev_, report.data(), report.size(), hid_timeout_ms(left));
      if (n > 0) return static_cast<std::size_t>(n);
      if (n == 0)
        return make_error(ErrorKind::timeout, "no input report from " + path_ + " in time");
      // A signal ends hidapi's poll with EINTR: wait again for what is left of the timeout.
      if (classify_hid_error(hid_error_text(dev_)) == HidFailure::interrupted &&
          left > Duration::zero())
        continue;
      return failure("hid_read_timeout");
    }
  }

  [[nodiscard]] std::string describe() const override { return "hidraw " + path_; }

 private:
  Error failure(const char* call) const {
    const std::string text = hid_error_text(dev_);
    const bool gone = classify_hid_error(text) == HidFailure::disconnected;
    return Error{gone ? ErrorKind::disconnected : ErrorKind::io, 0,
                 std::string(call) + " on " + path_ + ": " + text};
  }

  hid_device* dev_;
  std::string path_;
};

class HidapiEnumerator final : public HidEnumerator {
 public:
  Result<std::vector<HidDeviceInfo>> list(std::uint16_t vid, std::uint16_t pid) override {
    std::vector<HidDeviceInfo> out;
    hid_device_info* head = hid_enumerate(vid, pid);
    for (auto* d = head; d != nullptr; d = d->next) {
      HidDeviceInfo info;
      info.path = d->path ? d->path : "";
      info.vendor_id = d->vendor_id;
      info.product_id = d->product_id;
      info.serial = utf8_from_wide(d->serial_number);
      info.product = utf8_from_wide(d->product_string);
      info.interface_number = d->interface_number;
      out.push_back(std::move(info));
    }
    hid_free_enumeration(head);
    // hidapi returns NULL both for "none found" and for failure; an empty list is not an error.
    return out;
  }

  Result<std::unique_ptr<HidDevice>> open(const HidDeviceInfo& info) override {
    if (info.path.empty())
      return make_error(ErrorKind::invalid_argument, "HID device without a path");
    errno = 0;
    hid_device* dev = hid_open_path(info.path.c_str());
    if (dev == nullptr) {
      const int err = errno;
      const std::string text = hid_error_text(nullptr);
      if (err == ENOENT)
        return Error{ErrorKind::not_found, 0, "no HID device " + info.path + ": " + text};
      if (err == EACCES)
        return Error{ErrorKind::io, 0,
                     "cannot open " + info.path + ": " + text +
                         " (is the user in group plugdev? see docs/udev.md)"};
      return Error{ErrorKind::io, 0, "cannot open " + info.path + ": " + text};
    }
    return std::unique_ptr<HidDevice>(std::make_unique<HidapiDevice>(dev, info.path));
  }
};

}  // namespace

Result<std::unique_ptr<UsbEnumerator>> make_libusb_enumerator() {
  libusb_context* ctx = nullptr;
  if (const int r = libusb_init(&ctx); r != 0)
    return make_error(ErrorKind::io, "libusb_init: " + libusb_text(r));
  return std::unique_ptr<UsbEnumerator>(std::make_unique<LibusbEnumerator>(ctx));
}

Result<std::unique_ptr<HidEnumerator>> make_hidapi_enumerator() {
  // hid_init is idempotent; hid_exit is never called because other users may share hidapi.
  if (hid_init() != 0) return make_error(ErrorKind::io, "hid_init: " + hid_error_text(nullptr));
  return std::unique_ptr<HidEnumerator>(std::make_unique<HidapiEnumerator>());
}

}  // namespace swarmloc::hal::sys
