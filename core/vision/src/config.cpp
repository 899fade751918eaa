#include "swarmloc/vision/config.hpp"

#include <string>

namespace swarmloc::vision {

namespace {

hal::Error bad_key(const std::string& key, const std::string& why) {
  return hal::make_error(hal::ErrorKind::invalid_argument, key + ": " + why);
}

hal::Result<std::pair<int, int>> read_pair(const YAML::Node& n, const std::string& key, int lo,
                                           int hi) {
  if (!n.IsSequence() || n.size() != 2) return bad_key(key, "expected [min, max]");
  try {
    const int a = n[0].as<int>(), b = n[1].as<int>();
    if (a < lo || a > hi || b < lo || b > hi)
      return bad_key(key, "values must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                              "], got [" + std::to_string(a) + ", " + std::to_string(b) + "]");
    return std::pair{a, b};
  } catch (const YAML::Exception&) {
    return bad_key(key, "expected two integers");
  }
}

hal::Result<HsvRange> read_range(const YAML::Node& n, const std::string& key, HsvRange r) {
  if (!n) return r;
  if (!n.IsMap()) return bad_key(key, "expected a map with hue, saturation, value");
  for (const auto& kv : n) {
    const auto k = kv.first.as<std::string>();
    if (k != "hue" && k != "saturation" && k != "value")
      return bad_key(key + "." + k, "unknown key (hue, saturation, value)");
  }
  if (n["hue"]) {
    SWARMLOC_TRY_ASSIGN(auto p, read_pair(n["hue"], key + ".hue", 0, 179));
    r.h_min = static_cast<std::uint8_t>(p.first);
    r.h_max = static_cast<std::uint8_t>(p.second);
  }
  if (n["saturation"]) {
    SWARMLOC_TRY_ASSIGN(auto p, read_pair(n["saturation"], key + ".saturation", 0, 255));
    r.s_min = static_cast<std::uint8_t>(p.first);
    r.s_max = static_cast<std::uint8_t>(p.second);
  }
  if (n["value"]) {
    SWARMLOC_TRY_ASSIGN(auto p, read_pair(n["value"], key + ".value", 0, 255));
    r.v_min = static_cast<std::uint8_t>(p.first);
    r.v_max = static_cast<std::uint8_t>(p.second);
  }
  SWARMLOC_TRY(r.validate(key));
  return r;
}

template <class T>
hal::Status read_scalar(const YAML::Node& parent, const char* name, const std::string& prefix,
                        T& out) {
  const YAML::Node n = parent[name];
  if (!n) return {};
  try {
    out = n.as<T>();
  } catch (const YAML::Exception&) {
    return bad_key(prefix + "." + name, "not a number: '" + n.as<std::string>("?") + "'");
  }
  return {};
}

}  // namespace

hal::Result<LandmarkColours> landmark_colours_from_yaml(const YAML::Node& landmark) {
  LandmarkColours c;
  if (!landmark || landmark.IsNull()) return c;
  if (!landmark.IsMap()) return bad_key("landmark", "expected a map with upper and lower");
  SWARMLOC_TRY_ASSIGN(auto up, read_range(landmark["upper"], "landmark.upper", c.upper));
  SWARMLOC_TRY_ASSIGN(auto lo, read_range(landmark["lower"], "landmark.lower", c.lower));
  c.upper = up;
  c.lower = lo;
  return c;
}

hal::Result<ParticleDetectorConfig> particle_detector_config_from_yaml(const YAML::Node& landmark) {
  ParticleDetectorConfig cfg;
  SWARMLOC_TRY_ASSIGN(auto colours, landmark_colours_from_yaml(landmark));
  cfg.colours = colours;
  if (landmark && landmark.IsMap() && landmark["detector"]) {
    const YAML::Node d = landmark["detector"];
    const std::string p = "landmark.detector";
    if (!d.IsMap()) return bad_key(p, "expected a map");
    static const char* const kKeys[] = {"particles",
                                        "line_length_ratio",
                                        "samples_per_line",
                                        "min_half_separation_px",
                                        "max_half_separation_px",
                                        "position_sigma_px",
                                        "position_sigma_size_ratio",
                                        "velocity_sigma_px",
                                        "velocity_damping",
                                        "half_separation_log_sigma",
                                        "random_fraction",
                                        "hit_weight",
                                        "miss_weight",
                                        "border_px",
                                        "min_support",
                                        "detect_spread_px",
                                        "detect_spread_size_ratio",
                                        "seed"};
    for (const auto& kv : d) {
      const auto k = kv.first.as<std::string>();
      bool known = false;
      for (const char* kk : kKeys) known = known || k == kk;
      if (!known) return bad_key(p + "." + k, "unknown detector setting");
    }
    SWARMLOC_TRY(read_scalar(d, "particles", p, cfg.particles));
    SWARMLOC_TRY(read_scalar(d, "line_length_ratio", p, cfg.line_length_ratio));
    SWARMLOC_TRY(read_scalar(d, "samples_per_line", p, cfg.samples_per_line));
    SWARMLOC_TRY(read_scalar(d, "min_half_separation_px", p, cfg.min_half_separation_px));
    SWARMLOC_TRY(read_scalar(d, "max_half_separation_px", p, cfg.max_half_separation_px));
    SWARMLOC_TRY(read_scalar(d, "position_sigma_px", p, cfg.position_sigma_px));
    SWARMLOC_TRY(read_scalar(d, "position_sigma_size_ratio", p, cfg.position_sigma_size_ratio));
    SWARMLOC_TRY(read_scalar(d, "velocity_sigma_px", p, cfg.velocity_sigma_px));
    SWARMLOC_TRY(read_scalar(d, "velocity_damping", p, cfg.velocity_damping));
    SWARMLOC_TRY(read_scalar(d, "half_separation_log_sigma", p, cfg.half_separation_log_sigma));
    SWARMLOC_TRY(read_scalar(d, "random_fraction", p, cfg.random_fraction));
    SWARMLOC_TRY(read_scalar(d, "hit_weight", p, cfg.hit_weight));
    SWARMLOC_TRY(read_scalar(d, "miss_weight", p, cfg.miss_weight));
    SWARMLOC_TRY(read_scalar(d, "border_px", p, cfg.border_px));
    SWARMLOC_TRY(read_scalar(d, "min_support", p, cfg.min_support));
    SWARMLOC_TRY(read_scalar(d, "detect_spread_px", p, cfg.detect_spread_px));
    SWARMLOC_TRY(read_scalar(d, "detect_spread_size_ratio", p, cfg.detect_spread_size_ratio));
    SWARMLOC_TRY(read_scalar(d, "seed", p, cfg.seed));
  }
  SWARMLOC_TRY(cfg.validate().with_context("landmark"));
  return cfg;
}

}  // namespace swarmloc::vision
