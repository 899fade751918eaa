// The in-place writer of calibrated values: the value changes where it stands, every comment,
// blank line and the key order stay, and writing twice updates instead of adding a key.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "swarmloc/config/yaml_edit.hpp"

using swarmloc::config::set_scalar;
using swarmloc::config::set_scalars_in_file;

namespace {

const char* kFlow = R"(# unit S1
unit: S1
# the camera, calibrated below
camera: {endpoint: "v4l2:/dev/video0", width: 1920, latency_ms: 29.4}  # keep me
targets:
  - {id: S2}
)";

const char* kBlock = R"(unit: S1
camera:
  endpoint: "v4l2:/dev/video0"   # the See3CAM
  centre_column_px: 959.5 # from the datasheet
  # exposure below
  exposure_ms: 10

# the targets
targets:
  - {id: S2}
)";

std::string edit(const std::string& text, const std::string& key, const std::string& value) {
  auto r = set_scalar(text, "unit.yaml", "camera", key, value);
  INFO((r.ok() ? std::string() : r.error().message));
  REQUIRE(r.ok());
  return *r;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("a flow-map value is replaced where it stands, a new key added before the brace") {
  const std::string replaced = edit(kFlow, "latency_ms", "45.0");
  CHECK(replaced == std::string(kFlow).replace(std::string(kFlow).find("29.4"), 4, "45.0"));
  const std::string added = edit(kFlow, "centre_column_px", "1003.5");
  CHECK_THAT(added, Catch::Contains("camera: {endpoint: \"v4l2:/dev/video0\", width: 1920, "
                                    "latency_ms: 29.4, centre_column_px: 1003.5}  # keep me\n"));
  CHECK_THAT(added, Catch::StartsWith("# unit S1\nunit: S1\n# the camera, calibrated below\n"));
  CHECK_THAT(added, Catch::EndsWith("targets:\n  - {id: S2}\n"));
  // A second write updates the key the first one added.
  const std::string again = edit(added, "centre_column_px", "990.0");
  CHECK(count(again, "centre_column_px") == 1);
  CHECK_THAT(again, Catch::Contains("centre_column_px: 990.0}  # keep me"));
  CHECK(edit("camera: {}\n", "image_width", "1920") == "camera: {image_width: 1920}\n");
}

TEST_CASE("a block-map value keeps its comment, a new key goes after the section's last entry") {
  const std::string replaced = edit(kBlock, "centre_column_px", "1003.5");
  CHECK_THAT(replaced, Catch::Contains("  centre_column_px: 1003.5 # from the datasheet\n"));
  CHECK(replaced.size() == std::string(kBlock).size() + 1);  // "959.5" -> "1003.5", nothing else
  const std::string added = edit(kBlock, "image_width", "1920");
  CHECK_THAT(added, Catch::Contains("  exposure_ms: 10\n  image_width: 1920\n\n# the targets\n"));
  CHECK(count(edit(added, "image_width", "1280"), "image_width") == 1);
  CHECK_THAT(edit(added, "image_width", "1280"), Catch::Contains("  image_width: 1280\n"));
  // The last section of a file without a final newline.
  CHECK(edit("camera:\n  width: 640", "image_width", "640") ==
        "camera:\n  width: 640\n  image_width: 640\n");
}

TEST_CASE("a missing section is appended, a quoted or empty value replaced") {
  CHECK(edit("unit: S1\n", "latency_ms", "30.0") == "unit: S1\ncamera:\n  latency_ms: 30.0\n");
  CHECK(edit("unit: S1", "latency_ms", "30.0") == "unit: S1\ncamera:\n  latency_ms: 30.0\n");
  CHECK(edit("camera: {latency_ms: \"12\", width: 640}\n", "latency_ms", "30.0") ==
        "camera: {latency_ms: 30.0, width: 640}\n");
  CHECK(edit("camera:\n  latency_ms:\n  width: 640\n", "latency_ms", "30.0") ==
        "camera:\n  latency_ms: 30.0\n  width: 640\n");
}

TEST_CASE("what the writer cannot edit safely is refused, naming file, line and key") {
  auto list = set_scalar("unit: S1\ncamera:\n  latency_ms: [1, 2]\n", "unit.yaml", "camera",
                         "latency_ms", "3");
  REQUIRE_FALSE(list.ok());
  CHECK_THAT(list.error().message, Catch::StartsWith("unit.yaml:3: camera.latency_ms: "));
  auto scalar = set_scalar("camera: on\n", "unit.yaml", "camera", "latency_ms", "3");
  REQUIRE_FALSE(scalar.ok());
  CHECK_THAT(scalar.error().message, Catch::StartsWith("unit.yaml:1: camera: not a map"));
  auto broken = set_scalar("camera: {a: [1, 2}\n", "unit.yaml", "camera", "latency_ms", "3");
  REQUIRE_FALSE(broken.ok());
  CHECK_THAT(broken.error().message, Catch::StartsWith("unit.yaml:1: YAML: "));
}

TEST_CASE("a file is written only when every edit and the check passed") {
  const auto path = std::filesystem::temp_directory_path() / "swarmloc-test-yaml-edit.yaml";
  std::ofstream(path) << kFlow;
  const auto read = [&] {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  REQUIRE(set_scalars_in_file(path.string(), {{"camera", "centre_column_px", "1003.5"},
                                              {"camera", "image_width", "1920"}})
              .ok());
  CHECK_THAT(read(), Catch::Contains("latency_ms: 29.4, centre_column_px: 1003.5, image_width: "
                                     "1920}  # keep me"));
  const std::string before = read();
  auto refused = set_scalars_in_file(path.string(), {{"camera", "image_width", "640"}},
                                     [](const std::string&) -> swarmloc::hal::Status {
                                       return swarmloc::hal::make_error(
                                           swarmloc::hal::ErrorKind::invalid_argument, "no");
                                     });
  CHECK_FALSE(refused.ok());
  CHECK(read() == before);
  std::filesystem::remove(path);
}
