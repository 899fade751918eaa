// /dev + sysfs inventory for `swarmloc devices`.
#include "swarmloc/hal/linux/device_scan.hpp"

#include <gpiod.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <regex>

#include "swarmloc/hal/linux/serial_port.hpp"
#include "swarmloc/hal/usb.hpp"

namespace swarmloc::hal::sys {

namespace fs = std::filesystem;

namespace {

std::string read_line(const fs::path& file) {
  std::ifstream in(file);
  std::string s;
  if (in) std::getline(in, s);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  return s;
}

std::optional<std::uint16_t> read_hex16(const fs::path& file) {
  const std::string s = read_line(file);
  unsigned v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 16);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size() || v > 0xFFFF)
    return std::nullopt;
  return static_cast<std::uint16_t>(v);
}

// Natural order: i2c-2 before i2c-10.
bool natural_less(const std::string& a, const std::string& b) {
  const auto split = [](const std::string& s) {
    const auto pos = s.find_last_not_of("0123456789");
    const std::string stem = s.substr(0, pos + 1);
    const std::string digits = s.substr(pos + 1);
    return std::pair{stem, digits.empty() ? -1L : std::stol(digits)};
  };
  return split(a) < split(b);
}

// /dev entries whose name matches `pattern`, sorted naturally.
std::vector<std::string> dev_nodes(const ScanRoots& roots, const std::regex& pattern) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(roots.dev, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (std::regex_match(name, pattern)) names.push_back(name);
  }
  std::sort(names.begin(), names.end(), natural_less);
  return names;
}

// The USB device (the directory holding idVendor) at or above a sysfs device directory.
std::optional<UsbIds> usb_ids_above(const fs::path& device_link) {
  std::error_code ec;
  fs::path dir = fs::canonical(device_link, ec);
  if (ec) return std::nullopt;
  for (int up = 0; up < 5 && !dir.empty() && dir != dir.root_path();
       ++up, dir = dir.parent_path()) {
    if (fs::exists(dir / "idVendor", ec)) {
      auto vid = read_hex16(dir / "idVendor");
      auto pid = read_hex16(dir / "idProduct");
      if (vid && pid) return UsbIds{*vid, *pid};
      return std::nullopt;
    }
  }
  return std::nullopt;
}

std::string role_of(const std::optional<UsbIds>& ids) {
  return ids ? std::string(known_usb_name(ids->vendor_id, ids->product_id)) : std::string{};
}

std::string path_in(const ScanRoots& roots, const std::string& name) {
  return (fs::path(roots.dev) / name).string();
}

}  // namespace

std::vector<I2cAdapterEntry> scan_i2c_adapters(const ScanRoots& roots) {
  std::vector<I2cAdapterEntry> out;
  for (const auto& name : dev_nodes(roots, std::regex{"i2c-[0-9]+"}))
    out.push_back(
        {path_in(roots, name), read_line(fs::path(roots.sysfs) / "class/i2c-dev" / name / "name")});
  return out;
}

std::vector<GpioChipEntry> scan_gpio_chips(const ScanRoots& roots) {
  std::vector<GpioChipEntry> out;
  for (const auto& name : dev_nodes(roots, std::regex{"gpiochip[0-9]+"})) {
    GpioChipEntry e{path_in(roots, name), {}, -1};
    // Opening a chip only reads its info (GPIO_GET_CHIPINFO_IOCTL); no line is requested.
    if (gpiod_chip* c = gpiod_chip_open(e.path.c_str()); c != nullptr) {
      e.label = gpiod_chip_label(c);
      e.lines = static_cast<int>(gpiod_chip_num_lines(c));
      gpiod_chip_close(c);
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<VideoNodeEntry> scan_video_nodes(const ScanRoots& roots) {
  std::vector<VideoNodeEntry> out;
  for (const auto& name : dev_nodes(roots, std::regex{"video[0-9]+"})) {
    const fs::path sys = fs::path(roots.sysfs) / "class/video4linux" / name;
    VideoNodeEntry e;
    e.path = path_in(roots, name);
    e.name = read_line(sys / "name");
    const std::string index = read_line(sys / "index");
    int v = 0;
    if (!index.empty() &&
        std::from_chars(index.data(), index.data() + index.size(), v).ec == std::errc{})
      e.index = v;
    e.usb = usb_ids_above(sys / "device");
    e.role = role_of(e.usb);
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<SerialPortEntry> scan_serial_ports(const ScanRoots& roots) {
  std::vector<SerialPortEntry> out;
  for (const auto& name : dev_nodes(roots, std::regex{"tty(USB|ACM)[0-9]+"})) {
    const fs::path sys = fs::path(roots.sysfs) / "class/tty" / name / "device";
    SerialPortEntry e;
    e.path = path_in(roots, name);
    std::error_code ec;
    const fs::path driver = fs::read_symlink(sys / "driver", ec);
    if (!ec) e.driver = driver.filename().string();
    e.usb = usb_ids_above(sys);
    e.role = role_of(e.usb);
    if (auto latency = ftdi_latency_timer_ms(e.path, roots.sysfs); latency.ok()) {
      e.latency_ms = *latency;
      if (*latency >= kFtdiDefaultLatencyMs)
        e.warning = "FTDI latency timer is " + std::to_string(*latency) +
                    " ms: every reply waits that long in the adapter; install the swarmloc udev "
                    "rules or write 1 to " +
                    roots.sysfs + "/bus/usb-serial/devices/" + name + "/latency_timer";
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<SymlinkEntry> scan_swarmloc_links(const ScanRoots& roots) {
  std::vector<SymlinkEntry> out;
  std::error_code ec;
  const fs::path dir = fs::path(roots.dev) / "swarmloc";
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    SymlinkEntry e{it->path().string(), {}};
    std::error_code ec2;
    const fs::path target = fs::canonical(it->path(), ec2);
    if (!ec2) e.target = target.string();
    out.push_back(std::move(e));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.path < b.path; });
  return out;
}

}  // namespace swarmloc::hal::sys
