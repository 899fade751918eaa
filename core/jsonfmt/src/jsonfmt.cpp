#include "swarmloc/jsonfmt/jsonfmt.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace swarmloc::jsonfmt {

double round_significant(double v) {
  if (!std::isfinite(v)) return v;
  if (v == 0.0) return 0.0;
  // Through decimal text, so the result is the double nearest the rounded decimal (what a
  // reader parses back), not a product of binary scaling.
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", kSignificantDigits, v);
  return std::strtod(buf, nullptr);
}

void tidy(nlohmann::json& j) {
  if (j.is_number_float()) {
    j = round_significant(j.get<double>());
  } else if (j.is_structured()) {
    for (auto& v : j) tidy(v);
  }
}

nlohmann::json tidied(nlohmann::json j) {
  tidy(j);
  return j;
}

std::string dump(nlohmann::json j, int indent) {
  tidy(j);
  return j.dump(indent);
}

}  // namespace swarmloc::jsonfmt
