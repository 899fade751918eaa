// The `faults:` syntax (docs/simulator.md): scenario key and `swarmloc sim --faults FILE`;
// every bad entry names the file, the index and the key.
#include <catch2/catch.hpp>

#include <string>

#include "swarmloc/sim/faults.hpp"
#include "swarmloc/sim/scenario.hpp"

using namespace swarmloc;

namespace {

const char* kScenario = R"(name: tiny
units:
  - {id: S1, pose: [0, 0, 0], known: true}
  - {id: S2, pose: [3000, 0, 3.14159]}
experiment: {kind: network}
)";

std::string fault_error(const std::string& entry) {
  auto f = sim::parse_faults("faults:\n  - " + entry + "\n", "f.yaml");
  REQUIRE_FALSE(f.ok());
  return f.error().message;
}

}  // namespace

TEST_CASE("faults: every device and kind of the scenario syntax parses, sorted by time") {
  auto s = sim::parse_scenario(std::string(kScenario) + R"(faults:
  - {at: 12.0, unit: S2, device: dynamixel, kind: corrupt, count: 5}
  - {at: 20.0, unit: S1, device: lidar, kind: hang}
  - {at: 30.0, unit: S1, device: camera, kind: unplug, duration: 2.0}
  - {at: 40.0, unit: S2, device: process, kind: restart}
  - {at: 1.5, unit: S1, device: dynamixel, kind: late, delay_ms: 15, count: 2}
  - {at: 2.0, unit: S1, device: lidar, kind: nack-every, every: 3, duration: 1}
  - {at: 3.0, unit: S1, device: camera, kind: drop, count: 7}
  - {at: 4.0, unit: S1, device: dynamixel, kind: overload}
  - {at: 5.0, unit: S1, device: dynamixel, kind: corrupt-length}
)",
                               "tiny.yaml");
  if (!s) FAIL(s.error().message);
  REQUIRE(s->faults.size() == 9);
  CHECK(s->faults[0].type == sim::FaultType::dxl_late);
  CHECK(s->faults[0].delay_ms == 15.0);
  CHECK(s->faults[0].count == 2);
  CHECK(s->faults[1].type == sim::FaultType::lidar_nack_every);
  CHECK(s->faults[1].every == 3);
  CHECK(s->faults[1].duration_s == 1.0);
  CHECK(s->faults[2].type == sim::FaultType::camera_drop);
  CHECK(s->faults[3].type == sim::FaultType::dxl_overload);
  CHECK(s->faults[4].type == sim::FaultType::dxl_corrupt_length);
  CHECK(s->faults[4].count == 1);  // default: one reply
  CHECK(s->faults[5].type == sim::FaultType::dxl_corrupt);
  CHECK(s->faults[5].count == 5);
  CHECK(s->faults[6].type == sim::FaultType::lidar_hang);
  CHECK(s->faults[7].duration_s == 2.0);
  CHECK(s->faults[8].type == sim::FaultType::process_restart);
  CHECK(sim::kind_name(s->faults[4].type) == "corrupt-length");
  auto camera = sim::parse_faults(
      "faults:\n  - {at: 1, unit: S1, device: camera, kind: queue-error}\n  - {at: 2, unit: S1, "
      "device: camera, kind: stall}\n",
      "c.yaml");
  if (!camera) FAIL(camera.error().message);
  REQUIRE(camera->size() == 2);
  CHECK((*camera)[0].type == sim::FaultType::camera_queue_error);
  CHECK((*camera)[1].type == sim::FaultType::camera_stall);
  CHECK(sim::kind_name((*camera)[0].type) == "queue-error");
  CHECK(s->faults[8].origin == "tiny.yaml: faults[3]");  // the index as written
}

TEST_CASE("faults: a bad entry names the file, the index and the key") {
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: dynamixel, kind: melt}"),
             Catch::Contains(
                 "f.yaml:2: faults[0].kind: 'melt' is no dynamixel fault (known: drop, corrupt"));
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: toaster, kind: drop}"),
             Catch::Contains("faults[0].device: 'toaster' is no device"));
  CHECK_THAT(fault_error("{at: -1, unit: S1, device: lidar, kind: hang}"),
             Catch::Contains("f.yaml:2: faults[0].at: must be >= 0, got -1"));
  CHECK_THAT(fault_error("{at: x, unit: S1, device: lidar, kind: hang}"),
             Catch::Contains("faults[0].at: expected a number, got 'x'"));
  CHECK_THAT(fault_error("{unit: S1, device: lidar, kind: hang}"),
             Catch::Contains("faults[0].at: missing"));
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: camera, kind: unplug}"),
             Catch::Contains("faults[0].duration: missing"));
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: lidar, kind: hang, count: 2}"),
             Catch::Contains("faults[0].count: not used by a lidar hang fault"));
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: dynamixel, kind: drop, count: 0}"),
             Catch::Contains("faults[0].count: expected an integer in [1, 1000000]"));
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: dynamixel, kind: late}"),
             Catch::Contains("faults[0].delay_ms: missing"));
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: lidar, kind: nack-every, duration: 1}"),
             Catch::Contains("faults[0].every: missing"));
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: camera, kind: stall, duration: 2}"),
             Catch::Contains("faults[0].duration: not used by a camera stall fault"));
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: camera, kind: queue-error, count: 2}"),
             Catch::Contains("faults[0].count: not used by a camera queue-error fault"));
  CHECK_THAT(
      fault_error("{at: 1, unit: S1, device: camera, kind: freeze}"),
      Catch::Contains("'freeze' is no camera fault (known: drop, unplug, queue-error, stall)"));
  CHECK_THAT(fault_error("{at: 1, unit: S1, device: lidar, kind: hang, when: 3}"),
             Catch::Contains("f.yaml:2: faults[0].when: unknown key (known: at, unit"));
  auto second = sim::parse_faults(
      "faults:\n  - {at: 1, unit: S1, device: lidar, kind: hang}\n  - {at: 2, unit: S1, device: "
      "lidar}\n",
      "g.yaml");
  REQUIRE_FALSE(second.ok());
  CHECK_THAT(second.error().message, Catch::Contains("g.yaml:3: faults[1].kind: missing"));
  auto top = sim::parse_faults("fault:\n  - {at: 1}\n", "h.yaml");
  REQUIRE_FALSE(top.ok());
  CHECK_THAT(top.error().message,
             Catch::Contains("h.yaml: expected a YAML map with a 'faults:' list"));
}

TEST_CASE("faults: a fault on a unit the scenario does not have names the unit key") {
  auto s = sim::parse_scenario(
      std::string(kScenario) + "faults:\n  - {at: 1, unit: S9, device: lidar, kind: hang}\n",
      "tiny.yaml");
  REQUIRE_FALSE(s.ok());
  CHECK_THAT(s.error().message, Catch::Contains("tiny.yaml: faults[0].unit: 'S9' is not a "
                                                "measuring unit of the scenario (units: S1, S2)"));
  auto f = sim::load_faults("/nonexistent/faults.yaml");
  REQUIRE_FALSE(f.ok());
  CHECK_THAT(f.error().message,
             Catch::Contains("/nonexistent/faults.yaml: cannot open faults file"));
}
