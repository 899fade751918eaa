#include "swarmloc/record/recording_transport.hpp"

namespace swarmloc::record {

using transport::MessageKind;

hal::Status RecordingTransport::publish(const transport::Message& message) {
  auto r = inner_.publish(message);
  const auto kind = transport::kind_of(message);
  // A failed write is counted by the writer (the base reports it); the base's loop goes on.
  if (r && (kind == MessageKind::pose || kind == MessageKind::schedule))
    (void)log_->message("tx", clock_.now(), message);
  return r;
}

hal::Status RecordingTransport::subscribe(MessageKind kind, const std::string& unit,
                                          transport::Handler handler) {
  if (kind != MessageKind::measurement) return inner_.subscribe(kind, unit, std::move(handler));
  return inner_.subscribe(kind, unit, [this, h = std::move(handler)](const transport::Message& m) {
    (void)log_->message("rx", clock_.now(), m, polls_);
    h(m);
  });
}

}  // namespace swarmloc::record
