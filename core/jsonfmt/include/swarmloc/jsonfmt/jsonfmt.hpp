// How every JSON document swarmloc writes spells its numbers (docs/cli.md, "JSON conventions"):
// integers stay JSON integers; a non-integer number is rounded to kSignificantDigits
// significant digits and written in the shortest form that reads back as that value, so
// 0.1 + 0.2 is written 0.3, not 0.30000000000000004. Non-finite numbers are left to the caller
// (nlohmann writes them as null).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace swarmloc::jsonfmt {

// Nine significant digits resolve 0.1 µm at 10 m, 1 nrad in an angle, 1 µs in 15 minutes; the
// noise of double arithmetic sits in the 16th-17th digit, far below.
inline constexpr int kSignificantDigits = 9;

// `v` rounded to kSignificantDigits significant digits (-0.0 becomes 0.0; non-finite unchanged).
double round_significant(double v);

// Every floating-point number in `j` (recursively) rounded by round_significant.
void tidy(nlohmann::json& j);
[[nodiscard]] nlohmann::json tidied(nlohmann::json j);

// tidy() then dump: one line with indent < 0, else pretty with that indent.
[[nodiscard]] std::string dump(nlohmann::json j, int indent = -1);

}  // namespace swarmloc::jsonfmt
