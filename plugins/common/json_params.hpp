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

// params.<key> as an integer in [lo, hi] into `out`; false with `error` naming the key and the
// range otherwise (out untouched).
inline bool integer_param(const std::string& key, const nlohmann::json& v, long long lo,
                          long long hi, int& out, std::string& error) {
  if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi) {
    error = "params." + key + ": expected an integer in [" + std::to_string(lo) + ", " +
            std::to_string(hi) + "]";
    return false;
  }
  out = static_cast<int>(v.get<long long>());
  return true;
}

// params.<key> as true or false into `out`; false with `error` naming the key otherwise.
inline bool boolean_param(const std::string& key, const nlohmann::json& v, bool& out,
                          std::string& error) {
  if (!v.is_boolean()) {
    error = "params." + key + ": expected true or false";
    return false;
  }
  out = v.get<bool>();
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
