// What the browser view shows, as one JSON document (docs/view.md "Snapshot"): every unit's
// published pose and 2σ covariance, the recent measurements, the LiDAR schedule now, and per
// unit what the base knows of its link (rates, gaps, sync state); from the simulator also the
// true poses, the unit runtimes' state and each unit's error over time.
//
// Built on the base station's loop from its public accessors; the server (server.hpp) only
// hands the text out.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "swarmloc/base/base_station.hpp"
#include "swarmloc/geometry/pose2.hpp"

namespace swarmloc::view {

// The snapshot format's version ("version"); a reader that sees another refuses it.
inline constexpr int kSnapshotVersion = 1;

// What the caller knows beyond the base station.
struct SnapshotExtras {
  std::string source = "base";  // "base", "sim" or "replay"
  double now_s = 0;             // the base's clock now (swarm time, s)
  // The simulator's (or a simulator log's) truth; empty from a real base station.
  std::map<std::string, geometry::Pose2> truth_units;
  std::map<std::string, Eigen::Vector2d> truth_landmarks;
  // Per unit id, what its runtime reports (the simulator's harness): any JSON object.
  std::map<std::string, nlohmann::json> runtime;
  // The base's link as its caller sees it (the MQTT client's counts): any JSON, or null.
  nlohmann::json transport;
};

struct SnapshotLimits {
  double recent_s = 3.0;           // measurements stamped this long before now are drawn
  std::size_t max_lines = 400;     // ... at most this many (the newest)
  std::size_t error_points = 120;  // error-over-time points kept per unit (sim)
  double error_every_s = 1.0;      // ... one per this much base time
  double rate_window_s = 5.0;      // measurements/s: accepted over this much base time
};

// Stateful across snapshots: the rates, the "last seen" times and the error history are made
// from what earlier snapshots saw. One builder per base station; not thread-safe (the base's
// loop calls it).
class SnapshotBuilder {
 public:
  explicit SnapshotBuilder(SnapshotLimits limits = {}) : limits_(limits) {}
  [[nodiscard]] nlohmann::json build(const base::BaseStation& station,
                                     const SnapshotExtras& extras);

 private:
  struct UnitTrack {
    std::deque<std::pair<double, std::uint64_t>> accepted;  // (t, accepted count) samples
    std::uint64_t last_accepted = 0;
    double last_seen_s = -1;  // base time the accepted count last grew (-1: never)
    std::deque<std::pair<double, double>> errors;  // (t, error mm)
  };
  SnapshotLimits limits_;
  std::map<std::string, UnitTrack> tracks_;
  std::uint64_t seq_ = 0;
};

// One snapshot from a fresh builder (no history: rates and last-seen from this instant only).
[[nodiscard]] nlohmann::json snapshot_json(const base::BaseStation& station,
                                           const SnapshotExtras& extras);

// A unit's sync state as it reported it in its newest time request (docs/runtime.md "Time"):
// the snapshot's `sync`, and `swarmloc base --json`'s `time_sync`.
[[nodiscard]] nlohmann::json sync_json(const timesync::UnitSyncInfo& info, double now_s);

// The text the server sends: compact, numbers as every swarmloc JSON spells them (jsonfmt).
[[nodiscard]] std::string snapshot_text(const nlohmann::json& snapshot);

}  // namespace swarmloc::view
