#include "swarmloc/timesync/time_server.hpp"

#include <algorithm>

#include "swarmloc/timesync/swarm_time.hpp"

namespace swarmloc::timesync {

TimeServer::TimeServer(transport::Transport& transport, hal::Clock& clock, std::uint64_t epoch,
                       std::function<bool(const std::string&)> known)
    : transport_(transport), clock_(clock), epoch_(epoch), known_(std::move(known)) {}

hal::Status TimeServer::start() {
  return transport_.subscribe(
      transport::MessageKind::time_request, "",
      [this](const transport::Message& m) { on_request(std::get<transport::TimeRequest>(m)); });
}

void TimeServer::on_request(const transport::TimeRequest& r) {
  if (known_ && !known_(r.header.unit)) {
    ++unknown_;
    return;
  }
  // t2 is when the request came off the network, not when poll() got round to it: the wait in
  // the inbox is the base's business and must not count as either leg of the round trip.
  const hal::TimePoint arrived =
      r.header.received != hal::TimePoint{} ? r.header.received : clock_.now();
  transport::TimeReply reply;
  reply.request_epoch = r.header.epoch;
  reply.request_seq = r.header.seq;
  reply.t2 = seconds_of(arrived);
  reply.header = {r.header.unit, epoch_, seq_, std::max(reply.t2, seconds_of(clock_.now())), {}};
  if (transport_.publish(reply)) {
    ++seq_;
    ++replies_;
  }
  auto& u = units_[r.header.unit];
  u.report = r.sync;
  ++u.requests;
  u.last_request_s = reply.t2;
}

}  // namespace swarmloc::timesync
