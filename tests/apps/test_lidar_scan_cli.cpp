// `swarmloc lidar scan` and `lidar --trace` against the simulated bus (`lidar --sim`), as a
// person runs them: the executable, its exit code, stdout and stderr apart.
#include <catch2/catch.hpp>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "process.hpp"

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out;
  std::string err;
};

Result lidar(std::vector<std::string> args) {
  args.insert(args.begin(), {swarmloc::test::swarmloc_binary(), "lidar", "--sim"});
  const fs::path out = fs::temp_directory_path() / ("lidar-scan-" + std::to_string(::getpid()));
  const auto p = swarmloc::test::spawn(args, out);
  int st = 0;
  REQUIRE(::waitpid(p.pid, &st, 0) == p.pid);
  Result r;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = swarmloc::test::slurp(out);
  r.err = swarmloc::test::slurp(out.string() + ".err");
  fs::remove(out);
  fs::remove(out.string() + ".err");
  return r;
}

}  // namespace

TEST_CASE("lidar scan finds the simulated LIDAR-Lite at 0x62 and marks it") {
  auto r = lidar({"--json", "scan"});
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  const json j = json::parse(r.out);
  CHECK(j["probe"] == "auto");
  CHECK(j["found"] == json::array({{{"address", "0x62"},
                                    {"probe", "quick_write"},
                                    {"note", "LIDAR-Lite v3 default address"}}}));
  auto text = lidar({"scan"});
  REQUIRE(text.code == 0);
  // The i2cdetect table: row 0x60, column 2.
  CHECK(text.out.find("60: -- -- 62 -- --") != std::string::npos);
  CHECK(text.out.find("00:                         -- --") != std::string::npos);
  CHECK(text.out.find("0x62  LIDAR-Lite v3 default address") != std::string::npos);
}

TEST_CASE("lidar scan probes the EEPROM ranges by reading, and reads everywhere when asked") {
  auto r = lidar({"--trace", "scan", "--probe", "read"});
  REQUIRE(r.code == 0);
  CHECK(r.err.find(" i2c 0x62 R [") != std::string::npos);
  CHECK(r.err.find(" i2c 0x62 W [] P") == std::string::npos);
  auto a = lidar({"--trace", "scan"});
  REQUIRE(a.code == 0);
  CHECK(a.err.find(" i2c 0x62 W [] P\n") != std::string::npos);  // quick write
  CHECK(a.err.find(" i2c 0x50 R (1 byte) nack") != std::string::npos);
  CHECK(a.err.find(" i2c 0x51 W [] nack") == std::string::npos);
}

TEST_CASE("lidar scan of a bus where nothing answers exits 4") {
  // A unit that NACKs every transfer it sees (read probes reach it; quick writes carry no
  // byte for it to refuse).
  auto r = lidar({"--sim-fault", "nack-every=1", "--json", "scan", "--probe", "read"});
  INFO(r.out << r.err);
  CHECK(r.code == 4);
  CHECK(json::parse(r.out)["found"] == json::array());
}

TEST_CASE("lidar --trace shows every I2C transfer of a reading with its bytes") {
  auto r = lidar({"--trace", "--sim-range", "1500", "read", "--count", "1"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  // The acquisition command (ACQ_COMMAND 0x00 <- 0x04) and the distance read from 0x8f with a
  // STOP between pointer write and read, as the LIDAR-Lite needs.
  CHECK(r.err.find(" i2c 0x62 W [00 04] P\n") != std::string::npos);
  CHECK(r.err.find(" i2c 0x62 W [8f] P R [") != std::string::npos);
}
