#include "swarmloc/view/server.hpp"

#include <fmt/format.h>
#include <httplib.h>
#include <sys/random.h>

#include <sys/socket.h>
#include <sys/time.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <condition_variable>
#include <csignal>
#include <fstream>
#include <mutex>
#include <thread>

namespace swarmloc::view {

using hal::ErrorKind;

namespace {

bool all_digits(std::string_view s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

// "127.a.b.c" with four numbers 0..255.
bool is_loopback_v4(std::string_view h) {
  int parts = 0;
  std::size_t start = 0;
  while (true) {
    const auto dot = h.find('.', start);
    const auto part = h.substr(start, dot == std::string_view::npos ? dot : dot - start);
    if (!all_digits(part) || part.size() > 3 || std::stoi(std::string(part)) > 255) return false;
    if (parts == 0 && part != "127") return false;
    ++parts;
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return parts == 4;
}

// The host of a Host header ("name", "name:port", "[v6]:port").
std::string_view host_of(std::string_view host_header) {
  if (!host_header.empty() && host_header.front() == '[') {
    const auto close = host_header.find(']');
    return close == std::string_view::npos ? host_header : host_header.substr(1, close - 1);
  }
  return host_header.substr(0, host_header.rfind(':'));
}

bool url_safe(unsigned char c) {
  return std::isalnum(c) != 0 || c == '.' || c == '_' || c == '~' || c == '-';
}

}  // namespace

hal::Result<ViewAddress> parse_view_address(std::string_view text) {
  const auto bad = [&](std::string_view why) {
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("'{}': {}; expected ADDR:PORT, e.g. 127.0.0.1:8080", text, why));
  };
  const auto colon = text.rfind(':');
  if (colon == std::string_view::npos) return bad("no port");
  std::string_view host = text.substr(0, colon);
  const std::string_view port = text.substr(colon + 1);
  if (!host.empty() && host.front() == '[') {
    if (host.size() < 3 || host.back() != ']') return bad("an IPv6 address needs [ and ]");
    host = host.substr(1, host.size() - 2);
  } else if (host.find(':') != std::string_view::npos) {
    return bad("an IPv6 address is written in brackets, [::1]:8080");
  }
  if (host.empty())
    return bad("no address (0.0.0.0 for every interface, 127.0.0.1 for this machine)");
  if (!all_digits(port) || port.size() > 5) return bad("the port is not a number");
  const int p = std::stoi(std::string(port));
  if (p > 65535) return bad("the port is outside 0..65535");
  return ViewAddress{std::string(host), p};
}

bool is_loopback(std::string_view host) {
  return host == "localhost" || host == "::1" || is_loopback_v4(host);
}

bool constant_time_equal(std::string_view given, std::string_view expected) {
  unsigned diff = given.size() == expected.size() ? 0U : 1U;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto g = i < given.size() ? static_cast<unsigned char>(given[i]) : 0U;
    diff |= g ^ static_cast<unsigned char>(expected[i]);
  }
  return diff == 0;
}

hal::Result<std::string> generate_token() {
  unsigned char bytes[16];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const auto n = ::getrandom(bytes + got, sizeof bytes - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      return hal::errno_error("view: getrandom for the token", errno);
    }
    got += static_cast<std::size_t>(n);
  }
  std::string t;
  for (unsigned char b : bytes) t += fmt::format("{:02x}", b);
  return t;
}

hal::Result<std::string> read_token_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in)
    return hal::make_error(ErrorKind::not_found,
                           fmt::format("'{}': cannot read the token file", file.string()));
  std::string line;
  std::getline(in, line);
  const auto first = line.find_first_not_of(" \t\r\n");
  const auto last = line.find_last_not_of(" \t\r\n");
  line = first == std::string::npos ? "" : line.substr(first, last - first + 1);
  if (line.empty())
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("'{}': the token file's first line is empty", file.string()));
  if (!std::all_of(line.begin(), line.end(), [](unsigned char c) { return url_safe(c); }))
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("'{}': a token has only letters, digits and . _ ~ - (it goes in a URL)",
                    file.string()));
  if (line.size() < 16)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("'{}': the token is {} characters; use 16 or more",
                                       file.string(), line.size()));
  return line;
}

struct ViewServer::Impl {
  httplib::Server http;
  std::thread thread;
  // The latest-value slot: the loop swaps it, every stream reads the newest.
  mutable std::mutex mutex;
  std::condition_variable changed;
  std::shared_ptr<const std::string> latest;
  std::uint64_t version = 0;
  bool stopping = false;
  std::atomic<std::uint64_t> requests{0}, streams_opened{0}, clients{0}, events_sent{0},
      unauthorized{0}, refused_busy{0}, bad_method{0}, bad_host{0}, published{0};
};

namespace {

// An event stream's place among max_clients, given back when its response is destroyed.
struct StreamSlot {
  explicit StreamSlot(std::atomic<std::uint64_t>& n) : clients(n) {}
  ~StreamSlot() { --clients; }
  StreamSlot(const StreamSlot&) = delete;
  StreamSlot& operator=(const StreamSlot&) = delete;
  std::atomic<std::uint64_t>& clients;
};

void common_headers(httplib::Response& res) {
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Referrer-Policy", "no-referrer");
}

void plain(httplib::Response& res, int status, const std::string& text) {
  res.status = status;
  res.set_content(text + "\n", "text/plain; charset=utf-8");
}

}  // namespace

ViewServer::ViewServer(ViewOptions options)
    : options_(std::move(options)), impl_(std::make_unique<Impl>()) {}

ViewServer::~ViewServer() {
  stop();
}

hal::Result<std::unique_ptr<ViewServer>> ViewServer::start(ViewOptions options) {
  if (options.token.empty() && !is_loopback(options.address.host))
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("{}: not a loopback address: a token is required", options.address.host));
  // A client that goes away mid-write would end the whole process with SIGPIPE: Debian's
  // cpp-httplib sends without MSG_NOSIGNAL. Ignored, the write fails with EPIPE and ends that
  // client's stream alone.
  (void)std::signal(SIGPIPE, SIG_IGN);
  std::unique_ptr<ViewServer> s(new ViewServer(std::move(options)));
  Impl& im = *s->impl_;
  const ViewOptions& o = s->options_;
  auto& http = im.http;
  // Every stream holds a thread; four more serve the page and the one-shot snapshot, and turn
  // away a stream over the cap.
  const std::size_t threads = o.max_clients + 4;
  http.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  const auto secs = [](std::chrono::milliseconds ms) {
    return std::pair<time_t, time_t>{ms.count() / 1000, (ms.count() % 1000) * 1000};
  };
  http.set_read_timeout(secs(o.read_timeout).first, secs(o.read_timeout).second);
  http.set_write_timeout(secs(o.write_timeout).first, secs(o.write_timeout).second);
  http.set_keep_alive_timeout(1);
  http.set_keep_alive_max_count(8);
  http.set_payload_max_length(4096);  // GET only: nothing to upload
  // A send() to a client that stopped reading blocks no longer than the write timeout (an
  // accepted socket inherits the listening socket's SO_SNDTIMEO); httplib's own wait before
  // each write has the same bound.
  http.set_socket_options([wt = o.write_timeout](socket_t sock) {
    const int yes = 1;
    (void)::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    timeval tv{};
    tv.tv_sec = static_cast<time_t>(wt.count() / 1000);
    tv.tv_usec = static_cast<suseconds_t>((wt.count() % 1000) * 1000);
    (void)::setsockopt(sock, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  });
  ViewServer* self = s.get();
  http.set_pre_routing_handler([self](const httplib::Request& req, httplib::Response& res) {
    Impl& m = *self->impl_;
    ++m.requests;
    common_headers(res);
    const std::string& token = self->options_.token;
    if (!token.empty()) {
      std::string given = req.get_param_value("token");
      const std::string auth = req.get_header_value("Authorization");
      if (given.empty() && auth.rfind("Bearer ", 0) == 0) given = auth.substr(7);
      if (!constant_time_equal(given, token)) {
        ++m.unauthorized;
        res.set_header("WWW-Authenticate", "Bearer");
        plain(res, 401,
              "401 unauthorized: this view needs its token (?token=... or Authorization: "
              "Bearer ...)");
        return httplib::Server::HandlerResponse::Handled;
      }
    } else if (!is_loopback(host_of(req.get_header_value("Host")))) {
      // A token-less server is on loopback; a page of another site that resolves its own name
      // to 127.0.0.1 (DNS rebinding) sends that name as the Host: it reads nothing here.
      ++m.bad_host;
      plain(res, 403, "403 forbidden: Host is not a loopback name");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (req.method != "GET" && req.method != "HEAD") {
      ++m.bad_method;
      res.set_header("Allow", "GET, HEAD");
      plain(res, 405, "405 method not allowed: the view is read-only (GET)");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  http.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Content-Security-Policy",
                   "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
                   "connect-src 'self'; img-src 'self' data:");
    res.set_content(std::string(view_page()), "text/html; charset=utf-8");
  });
  http.Get("/snapshot.json", [self](const httplib::Request&, httplib::Response& res) {
    std::shared_ptr<const std::string> snap;
    {
      std::lock_guard lock(self->impl_->mutex);
      snap = self->impl_->latest;
    }
    if (!snap) return plain(res, 503, "503 no snapshot yet");
    res.set_content(*snap, "application/json");
  });
  http.Get("/events", [self](const httplib::Request&, httplib::Response& res) {
    Impl& m = *self->impl_;
    if (++m.clients > self->options_.max_clients) {
      --m.clients;
      ++m.refused_busy;
      res.set_header("Retry-After", "5");
      return plain(res, 503,
                   fmt::format("503 busy: {} viewers already", self->options_.max_clients));
    }
    ++m.streams_opened;
    auto slot = std::make_shared<StreamSlot>(m.clients);
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider(
        "text/event-stream",
        [self, slot, seen = std::uint64_t{0}](std::size_t, httplib::DataSink& sink) mutable {
          Impl& state = *self->impl_;
          std::shared_ptr<const std::string> snap;
          {
            std::unique_lock lock(state.mutex);
            state.changed.wait_for(lock, self->options_.keepalive,
                                   [&] { return state.stopping || state.version != seen; });
            if (state.stopping) return false;
            if (state.version != seen && state.latest) {
              snap = state.latest;
              seen = state.version;
            }
          }
          // The snapshot is written outside the lock: a stuck client blocks this thread alone,
          // until the write timeout ends its stream.
          const std::string chunk =
              snap ? "event: snapshot\ndata: " + *snap + "\n\n" : std::string(": keep-alive\n\n");
          if (!sink.write(chunk.data(), chunk.size())) return false;
          if (snap) ++state.events_sent;
          return true;
        });
  });
  const auto& a = o.address;
  if (a.port == 0) {
    const int p = http.bind_to_any_port(a.host);
    if (p <= 0)
      return hal::make_error(
          ErrorKind::io,
          fmt::format("cannot listen on {}:0 (not an address of this machine?)", a.host));
    s->port_ = p;
  } else {
    if (!http.bind_to_port(a.host, a.port))
      return hal::make_error(ErrorKind::io,
                             fmt::format("cannot listen on {}:{} (port in use, or not an address "
                                         "of this machine)",
                                         a.host, a.port));
    s->port_ = a.port;
  }
  auto returned = std::make_shared<std::atomic<bool>>(false);
  im.thread = std::thread([&http, returned] {
    http.listen_after_bind();
    *returned = true;
  });
  // stop() ends a server that runs; one stopped before its thread got going would never end.
  while (!http.is_running() && !*returned)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  return s;
}

void ViewServer::publish(std::string snapshot) {
  auto next = std::make_shared<const std::string>(std::move(snapshot));
  {
    std::lock_guard lock(impl_->mutex);
    impl_->latest.swap(next);
    ++impl_->version;
  }
  impl_->changed.notify_all();
  ++impl_->published;
  // `next` (the snapshot replaced) is freed here unless a stream still writes it.
}

void ViewServer::stop() {
  if (!impl_) return;
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopping) return;
    impl_->stopping = true;
  }
  impl_->changed.notify_all();
  impl_->http.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::string ViewServer::url(bool with_token) const {
  const std::string& h = options_.address.host;
  const std::string host = h.find(':') != std::string::npos ? "[" + h + "]" : h;
  std::string u = fmt::format("http://{}:{}/", host, port_);
  if (with_token && !options_.token.empty()) u += "?token=" + options_.token;
  return u;
}

ViewStats ViewServer::stats() const {
  const Impl& m = *impl_;
  return {m.published.load(),    m.requests.load(),    m.streams_opened.load(),
          m.clients.load(),      m.events_sent.load(), m.unauthorized.load(),
          m.refused_busy.load(), m.bad_method.load(),  m.bad_host.load()};
}

}  // namespace swarmloc::view
