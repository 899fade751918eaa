// The view's HTTP server (core/view/server.hpp) on 127.0.0.1: what it serves, to how many, and
// that no client, however slow, dead or malformed, costs the publishing loop its time.
#include <catch2/catch.hpp>

#include <time.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <thread>
#include <vector>

#include "support/http_client.hpp"
#include "swarmloc/view/server.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;
using test::HttpConnection;

namespace {

std::unique_ptr<view::ViewServer> start(view::ViewOptions o = {}) {
  o.address = {"127.0.0.1", 0};
  auto s = view::ViewServer::start(std::move(o));
  REQUIRE(s.ok());
  return std::move(s).value();
}

// The data of the newest complete "snapshot" event in a stream's bytes so far.
std::string last_event(const std::string& stream) {
  const std::string tag = "event: snapshot\ndata: ";
  const auto at = stream.rfind(tag);
  if (at == std::string::npos) return {};
  const auto end = stream.find("\n\n", at + tag.size());
  if (end == std::string::npos) {  // the newest is not complete yet: the one before
    return stream.size() > tag.size() ? last_event(stream.substr(0, at)) : std::string();
  }
  return stream.substr(at + tag.size(), end - at - tag.size());
}

std::size_t events_in(const std::string& stream) {
  std::size_t n = 0;
  for (auto p = stream.find("event: snapshot"); p != std::string::npos;
       p = stream.find("event: snapshot", p + 1))
    ++n;
  return n;
}

// An event stream opened on its own connection.
std::unique_ptr<HttpConnection> open_stream(int port, const std::string& extra = "",
                                            int rcvbuf = 0) {
  auto c = std::make_unique<HttpConnection>(port, rcvbuf);
  REQUIRE(c->connected());
  REQUIRE(c->send(test::request("GET", "/events", extra)));
  return c;
}

template <class Pred>
bool eventually(Pred p, std::chrono::milliseconds within = 5000ms) {
  const auto end = std::chrono::steady_clock::now() + within;
  while (std::chrono::steady_clock::now() < end) {
    if (p()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return p();
}

}  // namespace

TEST_CASE("view server: the page, the newest snapshot and the event stream") {
  auto s = start();
  const std::string page = test::fetch(s->port(), test::request("GET", "/"));
  CHECK(test::status_of(page) == 200);
  CHECK(page.find("text/html") != std::string::npos);
  CHECK(page.find("<svg id=\"floor\"") != std::string::npos);
  CHECK(page.find("Content-Security-Policy: default-src 'none'") != std::string::npos);
  // Nothing is loaded from elsewhere: no URL with a scheme in the page.
  CHECK(test::body_of(page).find("http") == std::string::npos);
  CHECK(test::status_of(test::fetch(s->port(), test::request("GET", "/snapshot.json"))) == 503);
  CHECK(test::status_of(test::fetch(s->port(), test::request("GET", "/nothing"))) == 404);

  auto stream = open_stream(s->port());
  s->publish(R"({"seq":1})");
  stream->read_until([](const std::string& b) { return events_in(b) >= 1; }, 3000ms);
  CHECK(test::status_of(stream->received()) == 200);
  CHECK(stream->received().find("Content-Type: text/event-stream") != std::string::npos);
  CHECK(last_event(stream->received()) == R"({"seq":1})");
  for (int i = 2; i <= 4; ++i) {
    s->publish(R"({"seq":)" + std::to_string(i) + "}");
    std::this_thread::sleep_for(30ms);
  }
  stream->read_until([](const std::string& b) { return last_event(b) == R"({"seq":4})"; }, 3000ms);
  CHECK(last_event(stream->received()) == R"({"seq":4})");
  const std::string one = test::fetch(s->port(), test::request("GET", "/snapshot.json"));
  CHECK(test::status_of(one) == 200);
  CHECK(test::body_of(one) == R"({"seq":4})");
  CHECK(s->stats().published == 4);
  CHECK(s->stats().clients == 1);
  stream.reset();
  s->stop();
}

TEST_CASE("view server: a stream with nothing new sends keep-alive comments") {
  view::ViewOptions o;
  o.keepalive = 100ms;
  auto s = start(o);
  auto stream = open_stream(s->port());
  const auto got = stream->read_until(
      [](const std::string& b) { return b.find(": keep-alive\n\n") != std::string::npos; }, 3000ms);
  CHECK(got.find(": keep-alive\n\n") != std::string::npos);
  CHECK(events_in(got) == 0);
}

TEST_CASE("view server: max_clients streams at once each get every snapshot, one more gets 503") {
  view::ViewOptions o;
  o.max_clients = 16;
  auto s = start(o);
  std::vector<std::unique_ptr<HttpConnection>> streams;
  for (int i = 0; i < 16; ++i) streams.push_back(open_stream(s->port()));
  REQUIRE(eventually([&] { return s->stats().clients == 16; }));
  const std::string busy = test::fetch(s->port(), test::request("GET", "/events"));
  CHECK(test::status_of(busy) == 503);
  CHECK(s->stats().refused_busy == 1);
  // The page is still served while every stream slot is taken.
  CHECK(test::status_of(test::fetch(s->port(), test::request("GET", "/"))) == 200);
  s->publish(R"({"seq":7})");
  for (auto& c : streams) {
    c->read_until([](const std::string& b) { return events_in(b) >= 1; }, 3000ms);
    CHECK(last_event(c->received()) == R"({"seq":7})");
  }
  // A viewer that leaves gives its slot back.
  streams.pop_back();
  s->publish(R"({"seq":8})");  // the server notices the closed socket on its next write
  REQUIRE(eventually([&] { return s->stats().clients == 15; }));
  auto again = open_stream(s->port());
  again->read_until([](const std::string& b) { return events_in(b) >= 1; }, 3000ms);
  CHECK(test::status_of(again->received()) == 200);
  CHECK(last_event(again->received()) == R"({"seq":8})");
}

TEST_CASE(
    "view server: a client that never reads costs the publisher nothing and is dropped after the "
    "write timeout") {
  view::ViewOptions o;
  o.write_timeout = 300ms;
  auto s = start(o);
  // Never reads, with a small receive buffer: the server's writes to it block at once.
  auto stuck = open_stream(s->port(), "", 4096);
  auto healthy = open_stream(s->port());
  REQUIRE(eventually([&] { return s->stats().clients == 2; }));
  const std::string big(200'000, 'x');  // far more than the two sockets' buffers
  // publish()'s cost on the calling thread: its CPU time (what the loop spends; a loaded
  // machine's preemption does not count) and its wall time (waiting on a client would show
  // there, as the write timeout or more).
  std::vector<double> cpu_ms, wall_ms;
  std::atomic<bool> done{false};
  std::thread reader([&] {
    while (!done) healthy->read_until([](const std::string&) { return false; }, 50ms);
  });
  const auto thread_ms = [] {
    timespec ts{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
  };
  // 60 calls at 50 Hz: about 1.2 s, four times the write timeout, so the stuck stream ends
  // while the loop still publishes.
  for (int i = 0; i < 60; ++i) {
    std::string snap = R"({"seq":)" + std::to_string(i) + R"(,"pad":")" + big + "\"}";
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = thread_ms();
    s->publish(std::move(snap));
    cpu_ms.push_back(thread_ms() - c0);
    wall_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count());
    std::this_thread::sleep_for(20ms);  // a base loop publishing at 50 Hz
  }
  // The stuck stream is ended by the write timeout; the healthy one stays.
  CHECK(eventually([&] { return s->stats().clients == 1; }, 3000ms));
  done = true;
  reader.join();
  const auto pct = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  };
  WARN("publish() with a stuck client, "
       << cpu_ms.size() << " calls: CPU median " << pct(cpu_ms, 0.5) << " ms, p95 "
       << pct(cpu_ms, 0.95) << " ms; wall median " << pct(wall_ms, 0.5) << " ms, p95 "
       << pct(wall_ms, 0.95) << " ms, max " << pct(wall_ms, 1.0) << " ms");
  // Never the write timeout (300 ms): the loop did not wait for the stuck client. The bound
  // leaves room for a loaded machine's preemption (sanitizer suites run two tests per core);
  // the CPU figures above are for the note, not asserted: under TSan a call costs ten times
  // as much.
  CHECK(pct(wall_ms, 1.0) < 250.0);
  // The healthy client got snapshots all along, the newest among them.
  CHECK(events_in(healthy->received()) >= 10);
  // And the server stops promptly, the stuck client notwithstanding.
  const auto s0 = std::chrono::steady_clock::now();
  s->stop();
  CHECK(std::chrono::steady_clock::now() - s0 < 3s);
}

TEST_CASE("view server: a client that disconnects mid-stream gives its slot back") {
  view::ViewOptions o;
  o.keepalive = 100ms;
  auto s = start(o);
  for (int round = 0; round < 3; ++round) {
    auto c = open_stream(s->port());
    s->publish(R"({"seq":)" + std::to_string(round) + "}");
    c->read_until([](const std::string& b) { return events_in(b) >= 1; }, 3000ms);
    REQUIRE(events_in(c->received()) >= 1);
    c.reset();  // gone in the middle of the stream
    // Found out on the next write: a keep-alive comment within 100 ms.
    CHECK(eventually([&] { return s->stats().clients == 0; }, 3000ms));
  }
  CHECK(s->stats().streams_opened == 3);
  CHECK(test::status_of(test::fetch(s->port(), test::request("GET", "/snapshot.json"))) == 200);
}

TEST_CASE("view server: malformed requests get 4xx and the server goes on") {
  view::ViewOptions o;
  o.read_timeout = 300ms;
  auto s = start(o);
  const int port = s->port();
  CHECK(test::status_of(test::fetch(port, "HELLO\r\n\r\n")) == 400);
  CHECK(test::status_of(test::fetch(port, "GET /\r\n\r\n")) == 400);  // no HTTP version
  CHECK(test::status_of(test::fetch(port, "FROB / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")) == 400);
  const std::string long_uri =
      test::fetch(port, test::request("GET", "/" + std::string(20000, 'a')));
  CHECK(test::status_of(long_uri) >= 400);
  CHECK(test::status_of(long_uri) < 500);
  const int dots = test::status_of(test::fetch(port, test::request("GET", "/../../etc/passwd")));
  CHECK(dots >= 400);
  CHECK(dots < 500);
  // A client that sends half a request and nothing more is closed after the read timeout.
  HttpConnection half(port);
  REQUIRE(half.send("GET / HTTP/1.1\r\nHost: 127"));
  half.read_all(3000ms);
  CHECK(half.closed_by_peer());
  // Binary junk.
  std::string junk;
  for (int i = 0; i < 4096; ++i) junk += static_cast<char>((i * 37 + 11) % 256);
  const int j = test::status_of(test::fetch(port, junk + "\r\n\r\n"));
  CHECK((j == 0 || (j >= 400 && j < 500)));
  s->publish("{}");
  CHECK(test::status_of(test::fetch(port, test::request("GET", "/snapshot.json"))) == 200);
}

TEST_CASE("view server: read-only, every method but GET and HEAD is 405") {
  auto s = start();
  for (const char* m : {"POST", "PUT", "DELETE", "PATCH", "OPTIONS"}) {
    INFO(m);
    const std::string a = test::fetch(
        s->port(), test::request(m, "/events", "Content-Length: 2\r\n") + std::string("{}"));
    CHECK(test::status_of(a) == 405);
    CHECK(a.find("Allow: GET, HEAD") != std::string::npos);
  }
  CHECK(s->stats().bad_method == 5);
  CHECK(test::status_of(test::fetch(s->port(), test::request("HEAD", "/"))) == 200);
  CHECK(s->stats().clients == 0);
}

TEST_CASE("view server: with a token, a missing or wrong one is 401, the right one is let in") {
  view::ViewOptions o;
  o.token = "0123456789abcdef0123456789abcdef";  // token mode on loopback, as off it
  auto s = start(o);
  const int port = s->port();
  const auto status = [&](const std::string& path, const std::string& extra = "") {
    return test::status_of(test::fetch(port, test::request("GET", path, extra)));
  };
  for (const char* path : {"/", "/snapshot.json", "/events", "/nothing"}) {
    INFO(path);
    const std::string a = test::fetch(port, test::request("GET", path));
    CHECK(test::status_of(a) == 401);
    CHECK(a.find("WWW-Authenticate: Bearer") != std::string::npos);
  }
  CHECK(status("/?token=0123456789abcdef0123456789abcdee") == 401);  // one character off
  CHECK(status("/?token=0123456789abcdef") == 401);                  // a prefix
  CHECK(status("/?token=") == 401);
  CHECK(status("/", "Authorization: Bearer wrong\r\n") == 401);
  CHECK(status("/", "Authorization: Basic MDEyMzQ1Njc4OWFiY2RlZg==\r\n") == 401);
  // Not even a 405 before the token: nothing is said to a stranger.
  CHECK(test::status_of(test::fetch(port, test::request("POST", "/"))) == 401);
  CHECK(status("/?token=0123456789abcdef0123456789abcdef") == 200);
  CHECK(status("/", "Authorization: Bearer 0123456789abcdef0123456789abcdef\r\n") == 200);
  s->publish(R"({"seq":1})");
  auto stream = open_stream(port, "Authorization: Bearer 0123456789abcdef0123456789abcdef\r\n");
  stream->read_until([](const std::string& b) { return events_in(b) >= 1; }, 3000ms);
  CHECK(last_event(stream->received()) == R"({"seq":1})");
  CHECK(s->stats().unauthorized == 10);
  CHECK(s->url() ==
        "http://127.0.0.1:" + std::to_string(port) + "/?token=0123456789abcdef0123456789abcdef");
  CHECK(s->url(false) == "http://127.0.0.1:" + std::to_string(port) + "/");
}

TEST_CASE("view server: off loopback without a token it refuses to start") {
  view::ViewOptions o;
  o.address = {"0.0.0.0", 0};
  auto s = view::ViewServer::start(o);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == hal::ErrorKind::invalid_argument);
  CHECK(s.error().message.find("token") != std::string::npos);
}

TEST_CASE("view server: without a token, a Host that is not loopback is refused (DNS rebinding)") {
  auto s = start();
  const std::string a = test::fetch(
      s->port(), "GET / HTTP/1.1\r\nHost: evil.example:8080\r\nConnection: close\r\n\r\n");
  CHECK(test::status_of(a) == 403);
  for (const char* host : {"127.0.0.1:1", "localhost:8080", "[::1]:8080", "localhost"}) {
    INFO(host);
    CHECK(test::status_of(test::fetch(s->port(), "GET / HTTP/1.1\r\nHost: " + std::string(host) +
                                                     "\r\nConnection: close\r\n\r\n")) == 200);
  }
  CHECK(s->stats().bad_host == 1);
}

TEST_CASE("view server: a port in use is an io error naming the address") {
  auto first = start();
  view::ViewOptions o;
  o.address = {"127.0.0.1", first->port()};
  auto second = view::ViewServer::start(o);
  REQUIRE_FALSE(second.ok());
  CHECK(second.error().kind == hal::ErrorKind::io);
  CHECK(second.error().message.find("127.0.0.1:" + std::to_string(first->port())) !=
        std::string::npos);
}

TEST_CASE("view address: ADDR:PORT parsed, bad text refused with the reason") {
  auto a = view::parse_view_address("127.0.0.1:8080");
  REQUIRE(a.ok());
  CHECK(a->host == "127.0.0.1");
  CHECK(a->port == 8080);
  auto v6 = view::parse_view_address("[::1]:0");
  REQUIRE(v6.ok());
  CHECK(v6->host == "::1");
  CHECK(v6->port == 0);
  for (const char* bad : {"8080", "127.0.0.1", "127.0.0.1:", ":8080", "127.0.0.1:http",
                          "127.0.0.1:65536", "::1:8080", "[::1:8080", "127.0.0.1:-1"}) {
    INFO(bad);
    auto r = view::parse_view_address(bad);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().kind == hal::ErrorKind::invalid_argument);
    CHECK(r.error().message.find("ADDR:PORT") != std::string::npos);
  }
  CHECK(view::is_loopback("127.0.0.1"));
  CHECK(view::is_loopback("127.1.2.3"));
  CHECK(view::is_loopback("localhost"));
  CHECK(view::is_loopback("::1"));
  CHECK_FALSE(view::is_loopback("0.0.0.0"));
  CHECK_FALSE(view::is_loopback("127.0.0.1.example"));
  CHECK_FALSE(view::is_loopback("127.0.0"));
  CHECK_FALSE(view::is_loopback("192.168.1.2"));
  CHECK_FALSE(view::is_loopback("localhost.evil"));
}

TEST_CASE("view token: compared in full, generated at random, read from a file") {
  CHECK(view::constant_time_equal("abc", "abc"));
  CHECK_FALSE(view::constant_time_equal("abd", "abc"));
  CHECK_FALSE(view::constant_time_equal("ab", "abc"));
  CHECK_FALSE(view::constant_time_equal("abcd", "abc"));
  CHECK_FALSE(view::constant_time_equal("", "abc"));
  std::set<std::string> tokens;
  for (int i = 0; i < 8; ++i) {
    auto t = view::generate_token();
    REQUIRE(t.ok());
    CHECK(t->size() == 32);
    CHECK(t->find_first_not_of("0123456789abcdef") == std::string::npos);
    tokens.insert(*t);
  }
  CHECK(tokens.size() == 8);
  const auto dir = std::filesystem::temp_directory_path() / "swarmloc_view_token_test";
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  auto ok = view::read_token_file(write("ok", "  s3cret-token_0123456789  \nsecond line\n"));
  REQUIRE(ok.ok());
  CHECK(*ok == "s3cret-token_0123456789");
  CHECK_FALSE(view::read_token_file(write("empty", "\n")).ok());
  CHECK_FALSE(view::read_token_file(write("short", "abc\n")).ok());
  CHECK_FALSE(view::read_token_file(write("space", "abc def ghi jkl mno\n")).ok());
  CHECK_FALSE(view::read_token_file(write("amp", "abcdefghijklmnop&x=1\n")).ok());
  const auto missing = view::read_token_file(dir / "missing");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().message.find("missing") != std::string::npos);
  std::filesystem::remove_all(dir);
}
