// Checks of one params JSON value, shared by the plugins' parse_options.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

namespace swarmloc::plugin_common {

// A finite number >= 0 into `out`; false (out untouched) otherwise.
inline bool nonnegative_number(const nlohmann::json& v, double& out) {
  if (!v.is_number()) return false;
  const double d = v.get<double>();
  if (!std::isfinite(d) || d < 0.0) return false;
  out = d;
  return true;
}

// A finite number > 0 into `out`; false (out untouched) otherwise.
inline bool positive_number(const nlohmann::json& v, double& out) {
  if (!v.is_number()) return false;
  const double d = v.get<double>();
  if (!std::isfinite(d) || !(d > 0.0)) return false;
  out = d;
  return true;
}

// The params JSON object of create() into `j` (NULL or "" is {}); false with `error` on
// anything that is not a JSON object.
inline bool params_object(const char* params_json, nlohmann::json& j, std::string& error) {
  j = nlohmann::json::object();
  if (params_json == nullptr || params_json[0] == '\0') return true;
  j = nlohmann::json::parse(params_json, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    error = "params: not a JSON object";
    return false;
  }
  return true;
}

}  // namespace swarmloc::plugin_common
