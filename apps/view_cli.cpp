#include "view_cli.hpp"

#include <fmt/format.h>

#include <cstring>

#include "cli.hpp"

namespace swarmloc::app {

void add_view_options(CLI::App* cmd, ViewCliOptions& o) {
  cmd->add_option("--view", o.address,
                  "Serve the live browser view on ADDR:PORT (e.g. 127.0.0.1:8080; port 0: any "
                  "free one); off loopback a token is required (docs/view.md)");
  cmd->add_option("--view-token-file", o.token_file,
                  "The view's token, the first line of FILE (default: generated and printed "
                  "when --view is not a loopback address); given, every request needs it");
}

std::unique_ptr<ViewFeed> ViewFeed::start(const ViewCliOptions& o, std::string_view cmd,
                                          bool json) {
  if (o.address.empty()) {
    if (!o.token_file.empty()) {
      print_error(json, cmd, "invalid_argument", "--view-token-file: needs --view ADDR:PORT");
      exit_with(kExitUsage);
    }
    return nullptr;
  }
  const auto usage = [&](std::string_view option, const hal::Error& e) {
    const std::string why =
        e.sys_errno != 0 ? e.message + ": " + std::strerror(e.sys_errno) : e.message;
    print_error(json, cmd, hal::to_string(e.kind), fmt::format("{} {}", option, why));
    exit_with(kExitUsage);
  };
  auto address = view::parse_view_address(o.address);
  if (!address) usage("--view", address.error());
  view::ViewOptions vo;
  vo.address = *address;
  bool generated = false;
  if (!o.token_file.empty()) {
    auto t = view::read_token_file(o.token_file);
    if (!t) usage("--view-token-file", t.error());
    vo.token = *t;
  } else if (!view::is_loopback(vo.address.host)) {
    auto t = view::generate_token();
    if (!t) usage("--view", t.error());
    vo.token = *t;
    generated = true;
  }
  auto server = view::ViewServer::start(vo);
  if (!server) usage("--view:", server.error());
  auto& s = **server;
  // stderr: stdout is the command's own output (--json).
  if (generated)
    fmt::print(stderr,
               "swarmloc {}: view on {} (read-only; not a loopback address, so every request "
               "needs this token)\n",
               cmd, s.url(true));
  else if (!vo.token.empty())
    fmt::print(stderr, "swarmloc {}: view on {} (read-only; add ?token= from {})\n", cmd,
               s.url(false), o.token_file);
  else
    fmt::print(stderr, "swarmloc {}: view on {} (read-only, this machine only)\n", cmd,
               s.url(false));
  std::fflush(stderr);
  return std::unique_ptr<ViewFeed>(new ViewFeed(std::move(*server)));
}

bool ViewFeed::due() {
  const auto now = std::chrono::steady_clock::now();
  if (now < next_) return false;
  next_ = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                    std::chrono::duration<double>(1.0 / kViewRateHz));
  return true;
}

void ViewFeed::publish(const base::BaseStation& station, const view::SnapshotExtras& extras) {
  server_->publish(view::snapshot_text(builder_.build(station, extras)));
}

}  // namespace swarmloc::app
