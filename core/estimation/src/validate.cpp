#include "swarmloc/estimation/validate.hpp"

#include <fmt/format.h>
#include <cmath>
#include <unordered_map>

namespace swarmloc::estimation {

namespace {
hal::Error bad(std::string field, std::string what) {
  return hal::make_error(hal::ErrorKind::invalid_argument, fmt::format("{}: {}", field, what));
}
}  // namespace

hal::Status check_size(std::size_t nodes, std::size_t measurements) {
  if (nodes > kMaxNodes)
    return bad("units", fmt::format("{} units and landmarks, more than the {} one problem may have "
                                    "(docs/estimation.md, \"Size limit\")",
                                    nodes, kMaxNodes));
  if (measurements > kMaxMeasurements)
    return bad("measurements", fmt::format("{} measurements, more than the {} one problem may have "
                                           "(docs/estimation.md, \"Size limit\")",
                                           measurements, kMaxMeasurements));
  return {};
}

hal::Status validate(const Problem& problem) {
  SWARMLOC_TRY(check_size(problem.node_count(), problem.measurements.size()));
  std::unordered_map<std::string_view, std::size_t> seen;
  seen.reserve(problem.node_count());
  for (std::size_t i = 0; i < problem.units.size(); ++i) {
    const auto& u = problem.units[i];
    // Field names are built only on the error path: a valid 4000-measurement problem is
    // checked on every solve.
    auto field = [i] { return fmt::format("units[{}]", i); };
    if (u.id.empty()) return bad(field() + ".id", "must be a non-empty string");
    if (auto [it, fresh] = seen.emplace(u.id, i); !fresh)
      return bad(field() + ".id",
                 fmt::format("duplicate id '{}' (also units[{}])", u.id, it->second));
    if (u.pose) {
      const auto& p = u.pose->mean;
      if (!std::isfinite(p.x_mm) || !std::isfinite(p.y_mm) || !std::isfinite(p.phi_rad))
        return bad(field() + ".pose", "must hold finite x, y and phi");
      if (!geometry::is_covariance(u.pose->cov))
        return bad(field() + ".cov",
                   "must be a finite symmetric positive semi-definite 3x3 matrix");
    }
  }
  for (std::size_t i = 0; i < problem.landmarks.size(); ++i) {
    const auto& l = problem.landmarks[i];
    const std::string field = fmt::format("landmarks[{}]", i);
    if (l.id.empty()) return bad(field + ".id", "must be a non-empty string");
    if (auto [it, fresh] = seen.emplace(l.id, problem.units.size() + i); !fresh) {
      const auto other = it->second < problem.units.size()
                             ? fmt::format("units[{}]", it->second)
                             : fmt::format("landmarks[{}]", it->second - problem.units.size());
      return bad(field + ".id", fmt::format("duplicate id '{}' (also {})", l.id, other));
    }
  }
  const auto nodes = problem.node_count();
  for (std::size_t i = 0; i < problem.measurements.size(); ++i) {
    const auto& m = problem.measurements[i];
    const auto f = [i] { return fmt::format("measurements[{}]", i); };
    if (m.from >= problem.units.size())
      return bad(f() + ".from", fmt::format("unit index {} out of range ({} units)", m.from,
                                            problem.units.size()));
    if (m.to >= nodes)
      return bad(f() + ".to", fmt::format("node index {} out of range ({} nodes)", m.to, nodes));
    if (m.from == m.to)
      return bad(f() + ".to",
                 fmt::format("a unit cannot measure itself ('{}')", problem.units[m.from].id));
    auto positive = [&](double v, const char* name) -> hal::Status {
      if (!std::isfinite(v)) return bad(f() + "." + name, "must be a finite number");
      if (v <= 0.0) return bad(f() + "." + name, fmt::format("must be > 0, got {}", v));
      return {};
    };
    SWARMLOC_TRY(positive(m.rho_mm, "rho"));
    if (!std::isfinite(m.theta_rad)) return bad(f() + ".theta", "must be a finite number");
    SWARMLOC_TRY(positive(m.sigma_rho_mm, "sigma_rho"));
    SWARMLOC_TRY(positive(m.sigma_theta_rad, "sigma_theta"));
    if (!std::isfinite(m.t_s)) return bad(f() + ".t", "must be a finite number");
  }
  if (!std::isfinite(problem.t_s)) return bad("t", "must be a finite number");
  return {};
}

}  // namespace swarmloc::estimation
