// The camera tools' simulated source, `--device sim:` (apps/camera_source.hpp): the bench's
// landmark in view, so `detect` finds it on the middle column and `camera formats` lists the
// twin's one mode.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

#include "process.hpp"

using namespace swarmloc::test;
using Catch::Contains;

TEST_CASE("detect --device sim: finds the bench landmark on the middle column") {
  const auto r =
      run_swarmloc("detect --device sim: --width 640 --height 480 --iterations 15 --seed 3 --json");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out.substr(r.out.rfind('{')));
  CHECK(j.at("detected") == true);
  CHECK(j.at("width") == 640);
  CHECK(j.at("height") == 480);
  CHECK(std::abs(j.at("x").get<double>() - 319.5) < 8.0);
}

TEST_CASE("detect takes exactly one of --image and --device, and sim: has no parameters") {
  auto r = run_swarmloc("detect");
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Contains("exactly one of --image FILE and --device"));
  r = run_swarmloc("detect --device sim:foo --iterations 2");
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Contains("spelled sim:"));
}

TEST_CASE("camera formats --device sim: lists the simulated camera's mode") {
  const auto r = run_swarmloc("camera formats --device sim: --json");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  CHECK(j.at("card") == "simulated camera");
  REQUIRE(j.at("modes").size() == 1);
  CHECK(j.at("modes")[0].at("format") == "UYVY");
}
