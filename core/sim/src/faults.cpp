#include "swarmloc/sim/faults.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "faults_yaml.hpp"
#include "yaml_reader.hpp"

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

struct Parser : detail::YamlReader {
  FaultSpec entry(const YAML::Node& n, std::size_t index) const {
    const std::string p = fmt::format("faults[{}]", index);
    if (!n.IsMap()) fail(n, p, "expected a map like {at: 12.0, unit: S2, device: dynamixel, kind: corrupt, count: 5}");
    keys(n, p, {"at", "unit", "device", "kind", "count", "duration", "delay_ms", "every"});
    for (const char* required : {"at", "unit", "device", "kind"})
      if (!n[required]) fail(n, p + "." + required, "missing");
    FaultSpec f;
    f.origin = fmt::format("{}: {}", file, p);
    f.at_s = number(n["at"], p + ".at");
    if (f.at_s < 0) fail(n["at"], p + ".at", fmt::format("must be >= 0 s, got {}", f.at_s));
    f.unit = text(n["unit"], p + ".unit");
    if (f.unit.empty()) fail(n["unit"], p + ".unit", "must name a unit");
    const std::string device = text(n["device"], p + ".device");
    const std::string kind = text(n["kind"], p + ".kind");
    const KindInfo* k = nullptr;
    bool device_known = false;
    std::string kinds_of_device;
    for (const auto& c : kKinds) {
      if (to_string(c.device) != device) continue;
      device_known = true;
      kinds_of_device += (kinds_of_device.empty() ? "" : ", ") + std::string(c.name);
      if (c.name == kind) k = &c;
    }
    if (!device_known) fail(n["device"], p + ".device", fmt::format("'{}' is no device (dynamixel, lidar, camera, process)", device));
    if (!k) fail(n["kind"], p + ".kind", fmt::format("'{}' is no {} fault (known: {})", kind, device, kinds_of_device));
    f.type = k->type;
    auto refuse = [&](const char* key, bool used) {
      if (n[key] && !used) fail(n[key], p + "." + key, fmt::format("not used by a {} {} fault", device, kind));
    };
    refuse("count", k->count);
    refuse("duration", k->duration);
    refuse("delay_ms", k->delay);
    refuse("every", k->every);
    if (n["count"]) f.count = integer(n["count"], p + ".count", 1, 1'000'000);
    if (k->duration) {
      if (!n["duration"]) fail(n, p + ".duration", "missing (seconds the fault lasts)");
      f.duration_s = number(n["duration"], p + ".duration");
      if (!(f.duration_s > 0) || f.duration_s > 86400) fail(n["duration"], p + ".duration", "must be in (0, 86400] s");
    }
    if (k->delay) {
      if (!n["delay_ms"]) fail(n, p + ".delay_ms", "missing (how late the replies are)");
      f.delay_ms = number(n["delay_ms"], p + ".delay_ms");
      if (!(f.delay_ms > 0) || f.delay_ms > 10000) fail(n["delay_ms"], p + ".delay_ms", "must be in (0, 10000] ms");
    }
    if (k->every) {
      if (!n["every"]) fail(n, p + ".every", "missing (every n-th transaction is NACKed)");
      f.every = integer(n["every"], p + ".every", 1, 1000);
    }
    return f;
  }
};

}  // namespace

std::string_view to_string(FaultDevice d) noexcept {
  switch (d) {
    case FaultDevice::dynamixel: return "dynamixel";
    case FaultDevice::lidar: return "lidar";
    case FaultDevice::camera: return "camera";
    case FaultDevice::process: return "process";
  }
  return "?";
}

std::string_view kind_name(FaultType t) noexcept { return info(t).name; }
FaultDevice device_of(FaultType t) noexcept { return info(t).device; }

namespace detail {

hal::Result<std::vector<FaultSpec>> parse_fault_list(const YAML::Node& list, const std::string& file) {
  const Parser p{{file}};
  try {
    if (!list.IsSequence()) p.fail(list, "faults", "expected a list of {at, unit, device, kind, ...}");
    std::vector<FaultSpec> out;
    for (std::size_t i = 0; i < list.size(); ++i) out.push_back(p.entry(list[i], i));
    // Applied in time order; equal times keep the order written.
    std::stable_sort(out.begin(), out.end(), [](const FaultSpec& a, const FaultSpec& b) { return a.at_s < b.at_s; });
    return out;
  } catch (const detail::ParseError& f) {
    return hal::make_error(ErrorKind::invalid_argument, f.message);
  } catch (const YAML::Exception& e) {
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}:{}: faults: {}", file, e.mark.line + 1, e.msg));
  }
}

}  // namespace detail

hal::Result<std::vector<FaultSpec>> parse_faults(std::string_view yaml_text, const std::filesystem::path& name_for_errors) {
  const std::string file = name_for_errors.string();
  try {
    const YAML::Node root = YAML::Load(std::string(yaml_text));
    if (!root.IsMap() || !root["faults"])
      return hal::make_error(ErrorKind::invalid_argument, file + ": expected a YAML map with a 'faults:' list");
    for (const auto& kv : root)
      if (kv.first.as<std::string>() != "faults")
        return hal::make_error(ErrorKind::invalid_argument,
                               fmt::format("{}:{}: {}: unknown key (a faults file holds only 'faults:')", file,
                                           kv.first.Mark().line + 1, kv.first.as<std::string>()));
    return detail::parse_fault_list(root["faults"], file);
  } catch (const YAML::Exception& e) {
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}:{}: YAML: {}", file, e.mark.line + 1, e.msg));
  }
}

hal::Result<std::vector<FaultSpec>> load_faults(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return hal::make_error(ErrorKind::not_found, fmt::format("{}: cannot open faults file", file.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_faults(ss.str(), file);
}

hal::Status check_fault_units(const std::vector<FaultSpec>& faults, const std::vector<std::string>& unit_ids) {
  for (const auto& f : faults)
    if (std::find(unit_ids.begin(), unit_ids.end(), f.unit) == unit_ids.end()) {
      std::string list;
      for (const auto& u : unit_ids) list += (list.empty() ? "" : ", ") + u;
      return hal::make_error(ErrorKind::invalid_argument,
                             fmt::format("{}.unit: '{}' is not a measuring unit of the scenario (units: {})", f.origin, f.unit, list));
    }
  return {};
}

}  // namespace swarmloc::sim
