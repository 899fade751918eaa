// `swarmloc devices [--json]`: what is plugged in, as the kernel and libusb/hidapi see it.
// Bring-up starts here: is the U2D2 there, is its latency timer 1 ms, which /dev/i2c-N is the
// MCP2221A, which /dev/videoN is the See3CAM, did the udev rules make /dev/swarmloc/*?
#include <fmt/format.h>

#include <cstdio>
#include <string>

#include "cli.hpp"
#include "swarmloc/hal/linux/device_scan.hpp"
#include "swarmloc/hal/linux/usb_enum.hpp"

namespace swarmloc::app {

namespace {

using nlohmann::json;
namespace sys = hal::sys;

std::string hex4(std::uint16_t v) {
  return fmt::format("{:04x}", v);
}

struct Inventory {
  std::vector<hal::UsbDeviceInfo> usb;
  std::string usb_error;
  std::vector<hal::HidDeviceInfo> hid;
  std::string hid_error;
  std::vector<sys::I2cAdapterEntry> i2c;
  std::vector<sys::GpioChipEntry> gpio;
  std::vector<sys::VideoNodeEntry> video;
  std::vector<sys::SerialPortEntry> serial;
  std::vector<sys::SymlinkEntry> links;
};

Inventory take_inventory(const sys::ScanRoots& roots) {
  Inventory inv;
  if (auto e = sys::make_libusb_enumerator(); !e) {
    inv.usb_error = e.error().describe();
  } else if (auto list = (*e)->list(); !list) {
    inv.usb_error = list.error().describe();
  } else {
    inv.usb = std::move(list).value();
  }
  if (auto e = sys::make_hidapi_enumerator(); !e) {
    inv.hid_error = e.error().describe();
  } else if (auto list = (*e)->list(0, 0); !list) {
    inv.hid_error = list.error().describe();
  } else {
    inv.hid = std::move(list).value();
  }
  inv.i2c = sys::scan_i2c_adapters(roots);
  inv.gpio = sys::scan_gpio_chips(roots);
  inv.video = sys::scan_video_nodes(roots);
  inv.serial = sys::scan_serial_ports(roots);
  inv.links = sys::scan_swarmloc_links(roots);
  return inv;
}

json ids_json(const std::optional<sys::UsbIds>& ids) {
  if (!ids) return nullptr;
  return {{"vendor_id", hex4(ids->vendor_id)}, {"product_id", hex4(ids->product_id)}};
}

json to_json(const Inventory& inv) {
  json j;
  j["usb"] = json::array();
  for (const auto& d : inv.usb)
    j["usb"].push_back({{"vendor_id", hex4(d.vendor_id)},
                        {"product_id", hex4(d.product_id)},
                        {"bus", d.bus},
                        {"address", d.address},
                        {"manufacturer", d.manufacturer},
                        {"product", d.product},
                        {"serial", d.serial},
                        {"role", d.role},
                        {"known", !d.role.empty()}});
  j["usb_error"] = inv.usb_error.empty() ? json(nullptr) : json(inv.usb_error);
  j["hid"] = json::array();
  for (const auto& d : inv.hid) {
    const auto role = hal::known_usb_name(d.vendor_id, d.product_id);
    j["hid"].push_back({{"path", d.path},
                        {"vendor_id", hex4(d.vendor_id)},
                        {"product_id", hex4(d.product_id)},
                        {"product", d.product},
                        {"serial", d.serial},
                        {"interface", d.interface_number},
                        {"role", role},
                        {"known", !role.empty()}});
  }
  j["hid_error"] = inv.hid_error.empty() ? json(nullptr) : json(inv.hid_error);
  j["i2c"] = json::array();
  for (const auto& a : inv.i2c) j["i2c"].push_back({{"path", a.path}, {"name", a.name}});
  j["gpio"] = json::array();
  for (const auto& c : inv.gpio)
    j["gpio"].push_back({{"path", c.path},
                         {"label", c.label},
                         {"lines", c.lines < 0 ? json(nullptr) : json(c.lines)}});
  j["video"] = json::array();
  for (const auto& v : inv.video)
    j["video"].push_back({{"path", v.path},
                          {"name", v.name},
                          {"index", v.index < 0 ? json(nullptr) : json(v.index)},
                          {"usb", ids_json(v.usb)},
                          {"role", v.role},
                          {"known", !v.role.empty()}});
  j["serial"] = json::array();
  for (const auto& s : inv.serial)
    j["serial"].push_back({{"path", s.path},
                           {"driver", s.driver},
                           {"usb", ids_json(s.usb)},
                           {"role", s.role},
                           {"known", !s.role.empty()},
                           {"latency_timer_ms", s.latency_ms ? json(*s.latency_ms) : json(nullptr)},
                           {"warning", s.warning.empty() ? json(nullptr) : json(s.warning)}});
  j["links"] = json::array();
  for (const auto& l : inv.links)
    j["links"].push_back(
        {{"path", l.path}, {"target", l.target.empty() ? json(nullptr) : json(l.target)}});
  return j;
}

std::string role_suffix(std::string_view role) {
  return role.empty() ? std::string{} : fmt::format("  [{}]", role);
}

std::string ids_text(const std::optional<sys::UsbIds>& ids) {
  return ids ? fmt::format("{}:{}", hex4(ids->vendor_id), hex4(ids->product_id)) : "-";
}

void print_text(const Inventory& inv) {
  const auto heading = [](std::string_view title, bool empty) {
    fmt::print("{}:{}\n", title, empty ? " (none)" : "");
  };
  heading("USB devices (libusb)", inv.usb.empty());
  if (!inv.usb_error.empty()) fmt::print("  unavailable: {}\n", inv.usb_error);
  for (const auto& d : inv.usb) {
    std::string name = d.manufacturer;
    if (!d.product.empty()) name += (name.empty() ? "" : " ") + d.product;
    fmt::print("  {}:{}  bus {:03} addr {:03}  {}{}{}\n", hex4(d.vendor_id), hex4(d.product_id),
               d.bus, d.address, name, d.serial.empty() ? "" : " SN " + d.serial,
               role_suffix(d.role));
  }
  heading("HID devices (hidraw)", inv.hid.empty());
  if (!inv.hid_error.empty()) fmt::print("  unavailable: {}\n", inv.hid_error);
  for (const auto& d : inv.hid)
    fmt::print("  {}  {}:{}  {}  interface {}{}\n", d.path, hex4(d.vendor_id), hex4(d.product_id),
               d.product, d.interface_number,
               role_suffix(hal::known_usb_name(d.vendor_id, d.product_id)));
  heading("I2C buses (i2c-dev)", inv.i2c.empty());
  for (const auto& a : inv.i2c) fmt::print("  {}  {}\n", a.path, a.name);
  heading("GPIO chips", inv.gpio.empty());
  for (const auto& c : inv.gpio)
    fmt::print("  {}  {}{}\n", c.path, c.label,
               c.lines < 0 ? std::string{" (cannot open)"} : fmt::format(" ({} lines)", c.lines));
  heading("Video nodes", inv.video.empty());
  for (const auto& v : inv.video)
    fmt::print("  {}  {}  index {}  usb {}{}\n", v.path, v.name, v.index, ids_text(v.usb),
               role_suffix(v.role));
  heading("USB serial ports", inv.serial.empty());
  for (const auto& s : inv.serial) {
    fmt::print("  {}  {}  usb {}{}{}\n", s.path, s.driver.empty() ? "?" : s.driver, ids_text(s.usb),
               s.latency_ms ? fmt::format("  latency {} ms", *s.latency_ms) : std::string{},
               role_suffix(s.role));
  }
  heading("swarmloc links (udev)", inv.links.empty());
  for (const auto& l : inv.links)
    fmt::print("  {} -> {}\n", l.path, l.target.empty() ? "(dangling)" : l.target);
  std::fflush(stdout);  // warnings go after the listing, not interleaved by buffering
  for (const auto& s : inv.serial)
    if (!s.warning.empty())
      fmt::print(stderr, "swarmloc devices: warning: {}: {}\n", s.path, s.warning);
}

}  // namespace

void register_devices(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "devices", "List USB, HID, I2C, GPIO, video and serial devices swarmloc can use");
  struct Options {
    bool json = false;
    sys::ScanRoots roots;
  };
  auto opts = std::make_shared<Options>();
  cmd->add_flag("--json", opts->json, "One JSON object instead of text");
  // Hidden: point the /dev + sysfs scan at another tree (tests, chroots). libusb and hidapi
  // always look at the running system.
  cmd->add_option("--dev-root", opts->roots.dev, "Directory standing in for /dev")->group("");
  cmd->add_option("--sys-root", opts->roots.sysfs, "Directory standing in for /sys")->group("");
  cmd->callback([opts] {
    const Inventory inv = take_inventory(opts->roots);
    if (opts->json)
      print_json(to_json(inv));
    else
      print_text(inv);
  });
}

}  // namespace swarmloc::app
