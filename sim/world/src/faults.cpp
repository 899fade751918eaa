#include "swarmloc/sim/faults.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "faults_yaml.hpp"

namespace swarmloc::sim {

namespace {

using hal::ErrorKind;

struct KindInfo {
  FaultType type;
  FaultDevice device;
  std::string_view name;
  // Which optional keys mean something for this kind (anything else is refused).
  bool count, duration, delay, every;
};

// clang-format off
constexpr KindInfo kKinds[] = {
    {FaultType::dxl_drop,           FaultDevice::dynamixel, "drop",           true,  false, false, false},
    {FaultType::dxl_corrupt,        FaultDevice::dynamixel, "corrupt",        true,  false, false, false},
    {FaultType::dxl_corrupt_length, FaultDevice::dynamixel, "corrupt-length", true,  false, false, false},
    {FaultType::dxl_garbage,        FaultDevice::dynamixel, "garbage",        true,  false, false, false},
    {FaultType::dxl_late,           FaultDevice::dynamixel, "late",           true,  false, true,  false},
    {FaultType::dxl_overload,       FaultDevice::dynamixel, "overload",       false, false, false, false},
    {FaultType::dxl_overheat,       FaultDevice::dynamixel, "overheat",       false, false, false, false},
    {FaultType::lidar_hang,         FaultDevice::lidar,     "hang",           false, false, false, false},
    {FaultType::lidar_nack_every,   FaultDevice::lidar,     "nack-every",     false, true,  false, true},
    {FaultType::lidar_stuck_busy,   FaultDevice::lidar,     "stuck-busy",     false, false, false, false},
    {FaultType::camera_drop,        FaultDevice::camera,    "drop",           true,  false, false, false},
    {FaultType::camera_unplug,      FaultDevice::camera,    "unplug",         false, true,  false, false},
    {FaultType::camera_queue_error, FaultDevice::camera,    "queue-error",    false, false, false, false},
    {FaultType::camera_stall,       FaultDevice::camera,    "stall",          false, false, false, false},
    {FaultType::process_restart,    FaultDevice::process,   "restart",        false, false, false, false},
};
// clang-format on

const KindInfo& info(FaultType t) {
  for (const auto& k : kKinds)
    if (k.type == t) return k;
  return kKinds[0];
}

const KindInfo& kind_of(const config::Reader& r, const YAML::Node& n, const std::string& p) {
  const std::string device = r.text(n["device"], p + ".device");
  const std::string kind = r.text(n["kind"], p + ".kind");
  bool device_known = false;
  std::string kinds_of_device;
  for (const auto& c : kKinds) {
    if (to_string(c.device) != device) continue;
    device_known = true;
    kinds_of_device += (kinds_of_device.empty() ? "" : ", ") + std::string(c.name);
    if (c.name == kind) return c;
  }
  if (!device_known)
    r.fail(n["device"], p + ".device",
           fmt::format("'{}' is no device (dynamixel, lidar, camera, process)", device));
  r.fail(n["kind"], p + ".kind",
         fmt::format("'{}' is no {} fault (known: {})", kind, device, kinds_of_device));
}

// The keys only some kinds take: refused where the kind has no use for them, required where
// it needs them.
void parse_kind_keys(const config::Reader& r, const YAML::Node& n, const std::string& p,
                     const KindInfo& k, FaultSpec& f) {
  auto refuse = [&](const char* key, bool used) {
    if (n[key] && !used)
      r.fail(n[key], p + "." + key,
             fmt::format("not used by a {} {} fault", to_string(k.device), k.name));
  };
  refuse("count", k.count);
  refuse("duration", k.duration);
  refuse("delay_ms", k.delay);
  refuse("every", k.every);
  if (n["count"]) f.count = static_cast<int>(r.integer(n["count"], p + ".count", 1, 1'000'000));
  if (k.duration) {
    if (!n["duration"]) r.fail(n, p + ".duration", "missing (seconds the fault lasts)");
    f.duration_s = r.number(n["duration"], p + ".duration", config::Range::open_closed(0, 86400));
  }
  if (k.delay) {
    if (!n["delay_ms"]) r.fail(n, p + ".delay_ms", "missing (how late the replies are)");
    f.delay_ms = r.number(n["delay_ms"], p + ".delay_ms", config::Range::open_closed(0, 10000));
  }
  if (k.every) {
    if (!n["every"]) r.fail(n, p + ".every", "missing (every n-th transaction is NACKed)");
    f.every = static_cast<int>(r.integer(n["every"], p + ".every", 1, 1000));
  }
}

FaultSpec parse_entry(const config::Reader& r, const YAML::Node& n, std::size_t index) {
  const std::string p = fmt::format("faults[{}]", index);
  if (!n.IsMap())
    r.fail(n, p,
           "expected a map like {at: 12.0, unit: S2, device: dynamixel, kind: corrupt, count: 5}");
  r.keys(n, p, {"at", "unit", "device", "kind", "count", "duration", "delay_ms", "every"});
  for (const char* required : {"at", "unit", "device", "kind"})
    if (!n[required]) r.fail(n, p + "." + required, "missing");
  FaultSpec f;
  f.origin = fmt::format("{}: {}", r.file(), p);
  f.at_s = r.number(n["at"], p + ".at", config::Range::at_least(0));
  f.unit = r.text(n["unit"], p + ".unit");
  if (f.unit.empty()) r.fail(n["unit"], p + ".unit", "must name a unit");
  const KindInfo& k = kind_of(r, n, p);
  f.type = k.type;
  parse_kind_keys(r, n, p, k, f);
  return f;
}

}  // namespace

std::string_view to_string(FaultDevice d) noexcept {
  switch (d) {
    case FaultDevice::dynamixel:
      return "dynamixel";
    case FaultDevice::lidar:
      return "lidar";
    case FaultDevice::camera:
      return "camera";
    case FaultDevice::process:
      return "process";
  }
  return "?";
}

std::string_view kind_name(FaultType t) noexcept {
  return info(t).name;
}
FaultDevice device_of(FaultType t) noexcept {
  return info(t).device;
}

namespace detail {

std::vector<FaultSpec> parse_fault_list(const config::Reader& r, const YAML::Node& list) {
  if (!list.IsSequence())
    r.fail(list, "faults", "expected a list of {at, unit, device, kind, ...}");
  std::vector<FaultSpec> out;
  for (std::size_t i = 0; i < list.size(); ++i) out.push_back(parse_entry(r, list[i], i));
  // Applied in time order; equal times keep the order written.
  std::stable_sort(out.begin(), out.end(),
                   [](const FaultSpec& a, const FaultSpec& b) { return a.at_s < b.at_s; });
  return out;
}

}  // namespace detail

hal::Result<std::vector<FaultSpec>> parse_faults(std::string_view yaml_text,
                                                 const std::filesystem::path& name_for_errors) {
  const std::string file = name_for_errors.string();
  return config::parse_document<std::vector<FaultSpec>>(
      yaml_text, file, [&](const config::Reader& r, const YAML::Node& root) {
        if (!root["faults"])
          throw config::ParseError{file + ": expected a YAML map with a 'faults:' list"};
        r.keys(root, "", {"faults"});  // a faults file holds only `faults:`
        return detail::parse_fault_list(r, root["faults"]);
      });
}

hal::Result<std::vector<FaultSpec>> load_faults(const std::filesystem::path& file) {
  const auto text = config::read_text_file(file);
  if (!text)
    return text.error().with_context(fmt::format("{}: cannot open faults file", file.string()));
  return parse_faults(*text, file);
}

hal::Status check_fault_units(const std::vector<FaultSpec>& faults,
                              const std::vector<std::string>& unit_ids) {
  for (const auto& f : faults)
    if (std::find(unit_ids.begin(), unit_ids.end(), f.unit) == unit_ids.end()) {
      std::string list;
      for (const auto& u : unit_ids) list += (list.empty() ? "" : ", ") + u;
      return hal::make_error(
          ErrorKind::invalid_argument,
          fmt::format("{}.unit: '{}' is not a measuring unit of the scenario (units: {})", f.origin,
                      f.unit, list));
    }
  return {};
}

}  // namespace swarmloc::sim
