// The browser view's HTTP server (docs/view.md): the page, the newest snapshot, and a
// Server-Sent Events stream of snapshots. Read-only (GET and HEAD; any other method 405), on
// loopback unless told otherwise, a token required off loopback (or when asked), a cap on
// concurrent clients (then 503).
//
// The base station's loop only calls publish(): it swaps a shared_ptr in a latest-value slot
// under a mutex and wakes the streams. The server's own threads (cpp-httplib's pool) do every
// read and write, each with a timeout, and each stream only ever takes the newest snapshot:
// a slow or dead client costs its own thread and one snapshot, never the loop's time.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::view {

// "ADDR:PORT" of --view: an IPv4 address or a host name, or "[v6]"; PORT 0..65535 (0: any
// free port). The error says what is wrong with the text (the caller names the option).
struct ViewAddress {
  std::string host;
  int port = 0;
};
[[nodiscard]] hal::Result<ViewAddress> parse_view_address(std::string_view text);

// 127.0.0.0/8, ::1 and "localhost": only this machine can connect.
[[nodiscard]] bool is_loopback(std::string_view host);

// Equal in a time that depends on `expected`'s length only, never on where they differ.
[[nodiscard]] bool constant_time_equal(std::string_view given, std::string_view expected);

// 32 hex digits (128 bits) from the kernel's random source.
[[nodiscard]] hal::Result<std::string> generate_token();
// The token in `file`: its first line, surrounding white space removed; an empty or unreadable
// file, or one with characters outside the URL-safe set [A-Za-z0-9._~-], is an error.
[[nodiscard]] hal::Result<std::string> read_token_file(const std::filesystem::path& file);

struct ViewOptions {
  ViewAddress address{"127.0.0.1", 8080};
  // Required from every request as ?token= or "Authorization: Bearer"; empty: none, which
  // start() refuses off loopback.
  std::string token;
  std::size_t max_clients = 16;  // concurrent event streams; one more gets 503
  std::chrono::milliseconds write_timeout{2000};
  std::chrono::milliseconds read_timeout{2000};
  // A stream with nothing new sends a comment this often (a dead client shows in a write).
  std::chrono::milliseconds keepalive{1000};
};

struct ViewStats {
  std::uint64_t published = 0;       // snapshots handed over by the loop
  std::uint64_t requests = 0;        // requests answered, any status
  std::uint64_t streams_opened = 0;  // event streams started
  std::uint64_t clients = 0;         // event streams open now
  std::uint64_t events_sent = 0;     // snapshots written to streams
  std::uint64_t unauthorized = 0;    // 401
  std::uint64_t refused_busy = 0;    // 503 (max_clients open)
  std::uint64_t bad_method = 0;      // 405
  std::uint64_t bad_host = 0;        // 403: a Host that is not loopback on a token-less server
};

class ViewServer {
 public:
  // Binds and starts serving on a thread of its own. Errors: invalid_argument (off loopback
  // without a token), io (cannot listen there: in use, or not an address of this machine).
  [[nodiscard]] static hal::Result<std::unique_ptr<ViewServer>> start(ViewOptions options);
  ~ViewServer();  // stop()
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  // The newest snapshot (a JSON document, snapshot.hpp): swapped in under a mutex, O(1),
  // never waits on a client. Streams send it once each, skipping any they had no time for.
  void publish(std::string snapshot);
  // Ends every stream and the server (waits up to the write timeout for a stuck client).
  void stop();

  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] const std::string& host() const { return options_.address.host; }
  [[nodiscard]] const std::string& token() const { return options_.token; }
  // "http://HOST:PORT/", with "?token=..." when `with_token` and a token is set.
  [[nodiscard]] std::string url(bool with_token = true) const;
  [[nodiscard]] ViewStats stats() const;

 private:
  struct Impl;
  explicit ViewServer(ViewOptions options);
  ViewOptions options_;
  int port_ = 0;
  std::unique_ptr<Impl> impl_;
};

// The page (HTML with its script and style inline: nothing is loaded from elsewhere).
[[nodiscard]] std::string_view view_page();

}  // namespace swarmloc::view
