// The base station's side of swarm time: answers every unit's time_request with the request's
// arrival time t2 (the transport's receive stamp) and the reply's send time t3, both on the
// base's clock, under the base's epoch (a restarted base is a new epoch: units re-sync). It
// keeps the sync state each unit reports in its requests, for the base's report.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/transport/transport.hpp"

namespace swarmloc::timesync {

struct UnitSyncInfo {
  transport::SyncReport report;  // as the unit sent it in its newest request
  std::uint64_t requests = 0;
  double last_request_s = 0;  // base clock
};

class TimeServer {
 public:
  // `known`: units whose requests are answered (empty: all); others are counted and dropped.
  TimeServer(transport::Transport& transport, hal::Clock& clock, std::uint64_t epoch,
             std::function<bool(const std::string&)> known = {});
  hal::Status start();  // subscribes to every unit's time_request

  [[nodiscard]] const std::map<std::string, UnitSyncInfo>& units() const { return units_; }
  [[nodiscard]] std::uint64_t replies() const { return replies_; }
  [[nodiscard]] std::uint64_t unknown() const { return unknown_; }
  [[nodiscard]] std::uint64_t epoch() const { return epoch_; }

 private:
  void on_request(const transport::TimeRequest& r);

  transport::Transport& transport_;
  hal::Clock& clock_;
  std::uint64_t epoch_;
  std::function<bool(const std::string&)> known_;
  std::uint64_t seq_ = 0, replies_ = 0, unknown_ = 0;
  std::map<std::string, UnitSyncInfo> units_;
};

}  // namespace swarmloc::timesync
