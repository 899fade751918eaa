#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "swarmloc/jsonfmt/jsonfmt.hpp"

using nlohmann::json;
using swarmloc::jsonfmt::dump;
using swarmloc::jsonfmt::round_significant;

TEST_CASE("jsonfmt writes 0.1 + 0.2 as 0.3, not 0.30000000000000004") {
  CHECK(json(0.1 + 0.2).dump() == "0.30000000000000004");  // what nlohmann alone writes
  CHECK(dump(json(0.1 + 0.2)) == "0.3");
  CHECK(dump(json{{"v", 3 * 0.229}}) == "{\"v\":0.687}");
}

TEST_CASE("jsonfmt keeps integers as integers and whole doubles as numbers with a fraction") {
  CHECK(dump(json{{"count", 12}, {"t", 120.0}}) == "{\"count\":12,\"t\":120.0}");
  CHECK(dump(json(std::uint64_t{18446744073709551615u})) == "18446744073709551615");
  CHECK(dump(json(-0.0)) == "0.0");
}

TEST_CASE("jsonfmt keeps nine significant digits, at every scale") {
  CHECK(dump(json(1234.567891234)) == "1234.56789");
  CHECK(dump(json(3.14159265358979)) == "3.14159265");
  CHECK(dump(json(1.23456789012e-7)) == "1.23456789e-07");
  CHECK(dump(json(21600.000000000004)) == "21600.0");
  CHECK(round_significant(0.002) == 0.002);
}

TEST_CASE("jsonfmt rounds inside arrays and objects and leaves non-finite values to null") {
  const json j = {{"cov", {{0.1 + 0.2, 0.0}, {0.0, 1.0 / 3.0}}},
                  {"nan", std::numeric_limits<double>::quiet_NaN()}};
  CHECK(dump(j) == "{\"cov\":[[0.3,0.0],[0.0,0.333333333]],\"nan\":null}");
  CHECK(std::isinf(round_significant(std::numeric_limits<double>::infinity())));
}
