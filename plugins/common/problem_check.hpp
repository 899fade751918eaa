// Input checks every stateful plugin runs on a swl_problem before touching it, and the stable
// key of a node across calls (problem indices change from call to call; ids do not).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_set>

#include "swarmloc/estimator_abi.h"

namespace swarmloc::plugin_common {

// False with `error` naming the offending field: NULL arrays, missing or duplicate ids, a known
// unit's non-finite pose or covariance, a measurement's bad index or non-finite/non-positive
// values, a non-finite time.
inline bool validate_problem(const swl_problem& p, std::string& error) {
  if ((p.unit_count > 0 && p.units == nullptr) ||
      (p.landmark_count > 0 && p.landmarks == nullptr) ||
      (p.measurement_count > 0 && p.measurements == nullptr)) {
    error = "problem arrays are NULL";
    return false;
  }
  if (!std::isfinite(p.t)) return error = "problem t is not finite", false;
  std::unordered_set<std::string> ids;
  for (std::uint32_t i = 0; i < p.unit_count + p.landmark_count; ++i) {
    const bool unit = i < p.unit_count;
    const char* id = unit ? p.units[i].id : p.landmarks[i - p.unit_count].id;
    const std::string where =
        unit ? "unit " + std::to_string(i) : "landmark " + std::to_string(i - p.unit_count);
    if (id == nullptr || id[0] == '\0') return error = where + ": id is missing", false;
    if (!ids.insert(id).second) return error = where + " (" + id + "): duplicate id", false;
    if (!unit || p.units[i].known == 0) continue;
    for (double v : p.units[i].pose) {
      if (!std::isfinite(v)) return error = where + " (" + id + "): pose is not finite", false;
    }
    for (double v : p.units[i].cov) {
      if (!std::isfinite(v)) return error = where + " (" + id + "): cov is not finite", false;
    }
  }
  for (std::uint32_t k = 0; k < p.measurement_count; ++k) {
    const swl_measurement& m = p.measurements[k];
    const std::string where = "measurement " + std::to_string(k) + ": ";
    if (m.from >= p.unit_count) return error = where + "from is not a unit index", false;
    if (m.to >= p.unit_count + p.landmark_count) {
      return error = where + "to is not a unit or landmark index", false;
    }
    if (m.to == m.from) return error = where + "a unit cannot measure itself", false;
    if (!std::isfinite(m.rho) || m.rho < 0.0)
      return error = where + "rho must be finite and >= 0", false;
    if (!std::isfinite(m.theta)) return error = where + "theta is not finite", false;
    if (!std::isfinite(m.sigma_rho) || !(m.sigma_rho > 0.0)) {
      return error = where + "sigma_rho must be finite and > 0", false;
    }
    if (!std::isfinite(m.sigma_theta) || !(m.sigma_theta > 0.0)) {
      return error = where + "sigma_theta must be finite and > 0", false;
    }
    if (!std::isfinite(m.t)) return error = where + "t is not finite", false;
  }
  return true;
}

// "u:<id>" for a unit, "l:<id>" for a landmark: a unit and a landmark may share an id.
inline std::string node_key(const swl_problem& p, std::uint32_t node) {
  return node < p.unit_count ? "u:" + std::string(p.units[node].id)
                             : "l:" + std::string(p.landmarks[node - p.unit_count].id);
}

}  // namespace swarmloc::plugin_common
