// `--view ADDR:PORT` and `--view-token-file FILE` of `base`, `sim` and `replay`: the browser
// view of the base station (docs/view.md), fed from the command's own loop.
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>
#include <memory>
#include <string>
#include <string_view>

#include "swarmloc/view/server.hpp"
#include "swarmloc/view/snapshot.hpp"

namespace swarmloc::app {

struct ViewCliOptions {
  std::string address;     // --view; empty: no view
  std::string token_file;  // --view-token-file
};

void add_view_options(CLI::App* cmd, ViewCliOptions& o);

// One base station's view: the server, the snapshot builder, the pace (snapshots at most
// kViewRateHz of wall time).
class ViewFeed {
 public:
  static constexpr double kViewRateHz = 4.0;

  // nullptr without --view. A bad address, token file or a port that cannot be listened on
  // is a usage error naming the option (exit 2). Prints the address on stderr.
  static std::unique_ptr<ViewFeed> start(const ViewCliOptions& o, std::string_view cmd, bool json);

  // Whether a snapshot is due now (wall clock); the caller then builds the extras and publishes.
  [[nodiscard]] bool due();
  void publish(const base::BaseStation& station, const view::SnapshotExtras& extras);
  [[nodiscard]] view::ViewServer& server() { return *server_; }

 private:
  explicit ViewFeed(std::unique_ptr<view::ViewServer> s) : server_(std::move(s)) {}
  std::unique_ptr<view::ViewServer> server_;
  view::SnapshotBuilder builder_;
  std::chrono::steady_clock::time_point next_{};
};

}  // namespace swarmloc::app
