// The base station's log: records read back as written, a writer killed mid-run leaves every
// record it wrote readable, bad lines are named, and the recording transport logs what the
// base took in and sent.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "swarmloc/record/log.hpp"
#include "swarmloc/record/recording_transport.hpp"
#include "swarmloc/transport/in_process.hpp"

using namespace swarmloc;
using namespace swarmloc::record;

namespace {

std::filesystem::path temp_file(const std::string& name) {
  auto dir =
      std::filesystem::temp_directory_path() / ("swarmloc-log-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

transport::Measurement meas(const char* unit, std::uint64_t seq, double t) {
  transport::Measurement m;
  m.header = {unit, 7, seq, t};
  m.target = "S2";
  m.rho = 2558.4;
  m.theta = -2.3623;
  m.sigma_rho = 10.0;
  m.sigma_theta = 0.002;
  return m;
}

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_all(const std::filesystem::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary) << s;
}

}  // namespace

TEST_CASE("log: records read back as written, times exact to the nanosecond") {
  const auto file = temp_file("roundtrip.jsonl");
  {
    auto w = LogWriter::create(file);
    REQUIRE(w.ok());
    REQUIRE((*w)->header({{"source", "test"}, {"t0_ns", 43200000000000}}).ok());
    const auto t = from_ns(43200123456789);
    REQUIRE((*w)->message("rx", t, meas("S1", 3, 43200.1)).ok());
    Truth truth;
    truth.units["S1"] = {1.5, -2.25, 0.5};
    truth.landmarks["L1"] = {100.0, 200.0};
    REQUIRE((*w)->truth("score", t, truth).ok());
    REQUIRE((*w)->write({{"type", "end"}, {"t_ns", 43200200000000}}).ok());
    CHECK((*w)->records() == 4);
  }
  CHECK(read_all(file).rfind(R"({"type":"header","format":"swarmloc-log","version":1,)", 0) == 0);
  auto r = LogReader::open(file);
  REQUIRE(r.ok());
  CHECK(r->header()["source"] == "test");
  auto rx = r->next();
  REQUIRE(rx.ok());
  REQUIRE(rx->has_value());
  CHECK((*rx)->type == "rx");
  CHECK((*rx)->t_ns == 43200123456789);
  CHECK(to_ns(from_ns((*rx)->t_ns)) == 43200123456789);
  const auto& m = std::get<transport::Measurement>(*(*rx)->message);
  CHECK(m.header.unit == "S1");
  CHECK(m.header.seq == 3);
  CHECK(m.rho == 2558.4);
  auto sc = r->next();
  REQUIRE(sc.ok());
  REQUIRE((*sc)->truth);
  CHECK((*sc)->truth->units.at("S1").y_mm == -2.25);
  CHECK((*sc)->truth->landmarks.at("L1").y() == 200.0);
  auto end = r->next();
  REQUIRE(end.ok());
  CHECK((*end)->type == "end");
  auto none = r->next();
  REQUIRE(none.ok());
  CHECK(!none->has_value());
  CHECK(!r->truncated());
}

TEST_CASE("log: a writer killed with SIGKILL mid-run leaves every record it wrote readable") {
  const auto file = temp_file("killed.jsonl");
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    auto w = LogWriter::create(file);
    if (!w.ok()) ::_exit(1);
    (void)(*w)->header({{"source", "test"}});
    for (std::uint64_t i = 0;; ++i)
      (void)(*w)->message("rx", from_ns(static_cast<std::int64_t>(i) * 1000),
                          meas("S1", i, static_cast<double>(i)));
  }
  // Until the file holds a few thousand records (on a loaded machine the child may take a
  // while to start), then kill it wherever it is.
  for (int i = 0; i < 30000; ++i) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);  // (uintmax_t)-1 when absent
    if (!ec && size > 500000) break;
    ::usleep(1000);
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  auto r = LogReader::open(file);
  INFO((r.ok() ? std::string() : r.error().describe()));
  REQUIRE(r.ok());
  std::uint64_t n = 0;
  while (true) {
    auto rec = r->next();
    REQUIRE(rec.ok());  // never an error: at most a torn last line, reported
    if (!rec->has_value()) break;
    CHECK(std::get<transport::Measurement>(*(*rec)->message).header.seq == n);
    ++n;
  }
  CHECK(n > 1000);
}

TEST_CASE("log: a torn last record is reported and skipped, the records before it stand") {
  const auto file = temp_file("torn.jsonl");
  {
    auto w = LogWriter::create(file);
    REQUIRE(w.ok());
    REQUIRE((*w)->header({}).ok());
    REQUIRE((*w)->message("rx", from_ns(1), meas("S1", 0, 1.0)).ok());
    REQUIRE((*w)->message("rx", from_ns(2), meas("S1", 1, 2.0)).ok());
  }
  std::string text = read_all(file);
  text.resize(text.size() - 20);  // the last record cut mid-way, no newline
  write_all(file, text);
  auto r = LogReader::open(file);
  REQUIRE(r.ok());
  auto a = r->next();
  REQUIRE(a.ok());
  REQUIRE(a->has_value());
  auto b = r->next();
  REQUIRE(b.ok());
  CHECK(!b->has_value());
  CHECK(r->truncated());
}

TEST_CASE("log: a bad record in the middle is an error naming the file and the line") {
  const auto file = temp_file("bad.jsonl");
  write_all(file,
            "{\"type\":\"header\",\"format\":\"swarmloc-log\",\"version\":1}\n"
            "{\"type\":\"end\",\"t_ns\":5}\n"
            "not json\n"
            "{\"type\":\"end\",\"t_ns\":6}\n");
  auto r = LogReader::open(file);
  REQUIRE(r.ok());
  REQUIRE(r->next().ok());
  auto bad = r->next();
  REQUIRE(!bad.ok());
  CHECK(bad.error().message.find("bad.jsonl:3: not a JSON record") != std::string::npos);

  write_all(file,
            "{\"type\":\"header\",\"format\":\"swarmloc-log\",\"version\":1}\n"
            "{\"type\":\"rx\",\"t_ns\":5,\"msg\":{\"v\":1,\"kind\":\"measurement\"}}\n");
  auto r2 = LogReader::open(file);
  REQUIRE(r2.ok());
  auto bad2 = r2->next();
  REQUIRE(!bad2.ok());
  CHECK(bad2.error().message.find("bad.jsonl:2: rx record:") != std::string::npos);

  write_all(file,
            "{\"type\":\"header\",\"format\":\"swarmloc-log\",\"version\":1}\n"
            "{\"type\":\"end\"}\n");
  auto r3 = LogReader::open(file);
  REQUIRE(r3.ok());
  auto bad3 = r3->next();
  REQUIRE(!bad3.ok());
  CHECK(bad3.error().message.find("'t_ns' must be an integer") != std::string::npos);
}

TEST_CASE("log: another format or a newer version is refused at open") {
  const auto file = temp_file("version.jsonl");
  write_all(file, "{\"type\":\"header\",\"format\":\"swarmloc-log\",\"version\":2}\n");
  auto r = LogReader::open(file);
  REQUIRE(!r.ok());
  CHECK(r.error().message.find("log version 2; this swarmloc reads version 1") !=
        std::string::npos);
  write_all(file, "{\"a\":1}\n");
  CHECK(!LogReader::open(file).ok());
  CHECK(!LogReader::open(temp_file("absent.jsonl")).ok());
  CHECK(!LogReader::open(std::filesystem::temp_directory_path()).ok());
}

TEST_CASE("log: an unknown record type is kept for the reader to skip (a newer writer)") {
  const auto file = temp_file("newer.jsonl");
  write_all(file,
            "{\"type\":\"header\",\"format\":\"swarmloc-log\",\"version\":1}\n"
            "{\"type\":\"diagnostic\",\"t_ns\":5,\"x\":1}\n");
  auto r = LogReader::open(file);
  REQUIRE(r.ok());
  auto rec = r->next();
  REQUIRE(rec.ok());
  REQUIRE(rec->has_value());
  CHECK((*rec)->type == "diagnostic");
}

TEST_CASE("recording transport: logs every measurement the base takes in and what it publishes") {
  const auto file = temp_file("recording.jsonl");
  auto bus = transport::InProcessBus::create();
  auto base = bus->connect("base");
  auto s1 = bus->connect("S1");
  hal::ManualClock clock(from_ns(5'000'000'000));
  std::shared_ptr<LogWriter> w = std::move(LogWriter::create(file)).value();
  REQUIRE(w->header({}).ok());
  RecordingTransport rec(*base, clock, w);
  int handled = 0;
  REQUIRE(rec.subscribe(transport::MessageKind::measurement, "",
                        [&](const transport::Message&) { ++handled; })
              .ok());
  REQUIRE(s1->publish(meas("S1", 0, 4.9)).ok());
  REQUIRE(s1->publish(meas("S1", 1, 4.95)).ok());
  clock.advance(std::chrono::milliseconds(250));
  CHECK(rec.poll(std::chrono::milliseconds(0)) == 2);
  CHECK(handled == 2);
  transport::PoseEstimate p;
  p.header = {"S1", 1, 0, 5.25};
  p.x = 1;
  p.y = 2;
  p.phi = 0.5;
  p.cov = {1, 0, 0, 0, 1, 0, 0, 0, 0.01};
  REQUIRE(rec.publish(p).ok());
  // A second poll at the same instant: its reading is numbered apart from the first two.
  REQUIRE(s1->publish(meas("S1", 2, 5.0)).ok());
  CHECK(rec.poll(std::chrono::milliseconds(0)) == 1);
  auto r = LogReader::open(file);
  REQUIRE(r.ok());
  std::vector<std::string> types;
  std::vector<std::int64_t> times;
  std::vector<std::uint64_t> polls;
  while (true) {
    auto x = r->next();
    REQUIRE(x.ok());
    if (!x->has_value()) break;
    types.push_back((*x)->type);
    times.push_back((*x)->t_ns);
    polls.push_back((*x)->poll.value_or(0));
  }
  CHECK(types == std::vector<std::string>{"rx", "rx", "tx", "rx"});
  CHECK(times == std::vector<std::int64_t>(4, 5'250'000'000));
  CHECK(polls == std::vector<std::uint64_t>{1, 1, 0, 2});  // tx records carry none
}
