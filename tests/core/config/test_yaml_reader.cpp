#include <sys/stat.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "swarmloc/config/yaml_reader.hpp"

using namespace swarmloc;
using config::Range;
using config::Section;

namespace {

enum class Colour { red, green };
constexpr config::Name<Colour> kColours[] = {{"red", Colour::red}, {"green", Colour::green}};

struct Thing {
  std::string name = "none";
  double rate_hz = 1.0;
  int count = 3;
  bool on = false;
  Colour colour = Colour::red;
  std::optional<double> latency_ms;
  std::uint64_t seed = 7;
};

// A small config through the same calls the real parsers make.
hal::Result<Thing> parse(const std::string& text) {
  return config::parse_document<Thing>(
      text, "t.yaml", [](const config::Reader& r, const YAML::Node& doc) {
        const Section root(r, doc, "", {"name", "thing"});
        Thing t;
        t.name = root.text("name", "a word");
        const auto s =
            root.section("thing", {"rate_hz", "count", "on", "colour", "latency_ms", "seed"});
        s.get("rate_hz", t.rate_hz, Range::open_closed(0, 500));
        s.get("count", t.count, 1, 10);
        s.get("on", t.on);
        s.get("colour", t.colour, kColours);
        s.get("latency_ms", t.latency_ms);
        s.get("seed", t.seed);
        return t;
      });
}

std::string error_of(const std::string& text) {
  auto r = parse(text);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::invalid_argument);
  return r.error().message;
}

}  // namespace

TEST_CASE("config reader: present keys are read, absent ones keep the struct's defaults") {
  auto all = parse(
      "name: a\nthing:\n  rate_hz: 20\n  count: 4\n  on: true\n  colour: green\n  latency_ms: 2.5\n"
      "  seed: 18446744073709551615\n");
  REQUIRE(all.ok());
  CHECK(all->rate_hz == 20.0);
  CHECK(all->count == 4);
  CHECK(all->on);
  CHECK(all->colour == Colour::green);
  REQUIRE(all->latency_ms.has_value());
  CHECK(*all->latency_ms == 2.5);
  CHECK(all->seed == 18446744073709551615ULL);
  auto none = parse("name: a\n");
  REQUIRE(none.ok());
  CHECK(none->rate_hz == 1.0);
  CHECK(none->count == 3);
  CHECK_FALSE(none->latency_ms.has_value());
  CHECK(none->seed == 7);
  CHECK(parse("name: a\nthing: {count: 4.0}\n")->count == 4);  // an integral number is an integer
}

TEST_CASE("config reader: an unknown key names file, line and key path and lists the known ones") {
  CHECK(error_of("name: a\nthing:\n  rate_hz: 2\n  rate: 3\n") ==
        "t.yaml:4: thing.rate: unknown key (known: rate_hz, count, on, colour, latency_ms, seed)");
  CHECK(error_of("name: a\nthings: {}\n") == "t.yaml:2: things: unknown key (known: name, thing)");
}

TEST_CASE("config reader: a wrong type names file, line and key and what was expected") {
  CHECK(error_of("name: a\nthing: {rate_hz: fast}\n") ==
        "t.yaml:2: thing.rate_hz: expected a number, got 'fast'");
  CHECK(error_of("name: a\nthing: {on: maybe}\n") ==
        "t.yaml:2: thing.on: expected true or false, got 'maybe'");
  CHECK(error_of("name: [a, b]\n") == "t.yaml:1: name: expected a string");
  CHECK(error_of("name: a\nthing: {colour: blue}\n") ==
        "t.yaml:2: thing.colour: 'blue' unknown (red, green)");
  CHECK(error_of("name: a\nthing: {seed: -1}\n") ==
        "t.yaml:2: thing.seed: expected an integer >= 0");
  CHECK(error_of("name: a\nthing: [1, 2]\n") == "t.yaml:2: thing: expected a map");
  CHECK(error_of("name: a\nthing: {rate_hz: .nan}\n") == "t.yaml:2: thing.rate_hz: must be finite");
}

TEST_CASE("config reader: a value out of its range names the range and the value") {
  CHECK(error_of("name: a\nthing: {rate_hz: 0}\n") ==
        "t.yaml:2: thing.rate_hz: must be in (0, 500], got 0");
  CHECK(error_of("name: a\nthing: {rate_hz: 501}\n") ==
        "t.yaml:2: thing.rate_hz: must be in (0, 500], got 501");
  CHECK(error_of("name: a\nthing: {count: 11}\n") ==
        "t.yaml:2: thing.count: expected an integer in [1, 10]");
  CHECK(error_of("name: a\nthing: {count: 2.5}\n") ==
        "t.yaml:2: thing.count: expected an integer in [1, 10]");
  CHECK(Range::at_least(0).str() == ">= 0");
  CHECK(Range::above(0).str() == "> 0");
  CHECK(Range::closed_open(0.1, 1000).str() == "in [0.1, 1000)");
  CHECK(Range::above(0).contains(1e-9));
  CHECK_FALSE(Range::above(0).contains(0));
}

TEST_CASE("config reader: a missing required key is named with its section's line and a hint") {
  CHECK(error_of("thing: {}\n") ==
        "t.yaml: name: missing (a word)");  // top level: no line of its own
  config::Reader r("m.yaml");
  const YAML::Node doc = YAML::Load("a: 1\nsub:\n  x: 2\n");
  const Section sub(r, doc["sub"], "sub", {"x", "y"});
  try {
    (void)sub.number("y", {}, "metres");
    FAIL("no error");
  } catch (const config::ParseError& e) {
    CHECK(e.message == "m.yaml:3: sub.y: missing (metres)");
  }
}

TEST_CASE("config reader: bad YAML and a mapping used as a key are errors, never exceptions") {
  CHECK_THAT(error_of("name: a\nthing: {rate_hz: [\n"),
             Catch::StartsWith("t.yaml:") && Catch::Contains("YAML"));
  CHECK(error_of("? {a: 1}\n: 2\n") ==
        "t.yaml:1: (top level): a key must be a plain word, not a list or a map");
  CHECK(error_of("- 1\n- 2\n") == "t.yaml:1: (top level): expected a map of keys");
}

TEST_CASE("config reader: locate gives a validator's key the line it has in the document") {
  const config::Reader r("v.yaml");
  const YAML::Node doc = YAML::Load("a: 1\nlist:\n  - {id: x}\n  - {id: y, z: 2}\nsub: {k: 3}\n");
  auto at = [&](const std::string& msg) {
    return r.locate(doc, hal::make_error(hal::ErrorKind::invalid_argument, msg)).message;
  };
  CHECK(at("v.yaml: list[1].id: duplicate") == "v.yaml:4: list[1].id: duplicate");
  CHECK(at("v.yaml: sub.k: too big") == "v.yaml:5: sub.k: too big");
  CHECK(at("v.yaml: sub.absent: missing") ==
        "v.yaml:5: sub.absent: missing");  // its section's line
  CHECK(at("v.yaml: nowhere: at least one is needed") == "v.yaml: nowhere: at least one is needed");
  CHECK(at("other.yaml: a: not this file") == "other.yaml: a: not this file");
  CHECK(at("v.yaml: not a key path: why") == "v.yaml: not a key path: why");
}

TEST_CASE("read_text_file reads regular files only, up to its limit, without quoting them") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("swarmloc-read-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path small = dir / "small.yaml";
  std::ofstream(small) << "a: 1\n";
  auto ok = config::read_text_file(small);
  REQUIRE(ok.ok());
  CHECK(*ok == "a: 1\n");
  // procfs files are regular with st_size 0: read to their end all the same.
  auto proc = config::read_text_file("/proc/self/status");
  REQUIRE(proc.ok());
  CHECK_THAT(*proc, Catch::Contains("Name:"));

  auto zero = config::read_text_file("/dev/zero");
  REQUIRE_FALSE(zero.ok());
  CHECK(zero.error().message == "not a regular file (a device or FIFO)");
  auto d = config::read_text_file(dir);
  REQUIRE_FALSE(d.ok());
  CHECK(d.error().message == "a directory, not a file");
  const fs::path fifo = dir / "fifo";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  auto f = config::read_text_file(fifo);  // no writer: must not block
  REQUIRE_FALSE(f.ok());
  CHECK(f.error().kind == hal::ErrorKind::invalid_argument);

  const fs::path big = dir / "big.yaml";
  std::ofstream(big) << "secret: " << std::string(config::kMaxConfigBytes, 'x') << "\n";
  auto b = config::read_text_file(big);
  REQUIRE_FALSE(b.ok());
  CHECK_THAT(b.error().message, Catch::Contains("more than the 1024 KiB"));
  CHECK_THAT(b.error().message, !Catch::Contains("secret"));
  auto none = config::read_text_file(dir / "absent.yaml");
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().sys_errno == ENOENT);
  fs::remove_all(dir);
}

TEST_CASE("an alias is refused before the tree is built, naming file and line: no alias bomb") {
  auto r = parse("name: a\nthing: &t {count: 2}\n");  // an anchor alone is harmless
  REQUIRE(r.ok());
  auto a = parse("name: &n a\nthing: {count: 2, colour: *n}\n");
  REQUIRE_FALSE(a.ok());
  CHECK_THAT(a.error().message, Catch::StartsWith("t.yaml:2: YAML aliases (*name) are not"));
  // Nine nested aliases of nine: 9^8 nodes from a few hundred bytes, refused at once.
  std::string bomb = "name: x\nthing:\n  a: &a [x, x, x, x, x, x, x, x, x]\n";
  char prev = 'a';
  for (char n = 'b'; n <= 'h'; ++n, ++prev) {
    bomb += std::string("  ") + n + ": &" + n + " [";
    for (int i = 0; i < 9; ++i) bomb += std::string(i ? ", *" : "*") + prev;
    bomb += "]\n";
  }
  auto b = parse(bomb);
  REQUIRE_FALSE(b.ok());
  CHECK_THAT(b.error().message, Catch::Contains("t.yaml:4: YAML aliases"));
}

TEST_CASE("an error about a file that is not YAML config never quotes the file") {
  auto r = parse("root:x:0:0:secret-hash:19000:0:99999:7:::\ndaemon:*:19000\n");
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, !Catch::Contains("secret"));
  CHECK_THAT(r.error().message, Catch::StartsWith("t.yaml:"));
}

// Regressions found by fuzz/fuzz_{base,unit}_config.cpp and fuzz_scenario.cpp (inputs kept in
// fuzz/corpus/*/regression-document-loop.yaml): the alias check walked documents until yaml-cpp
// said there were no more, and after a malformed "---" it never did (a 10 s fuzzer timeout).
TEST_CASE("load_yaml ends on malformed multi-document input found by the fuzzers") {
  for (const char* target : {"base_config", "scenario", "unit_config"}) {
    const std::filesystem::path f = std::filesystem::path(SWARMLOC_SOURCE_DIR) / "fuzz/corpus" /
                                    target / "regression-document-loop.yaml";
    INFO(f);
    auto text = config::read_text_file(f);
    REQUIRE(text.ok());
    // Whatever it makes of the text (a node, a ParseError, a YAML exception): it returns.
    try {
      (void)config::load_yaml(*text, f.string());
    } catch (const config::ParseError&) {
    } catch (const YAML::Exception&) {
    }
    SUCCEED("returned");
  }
}
