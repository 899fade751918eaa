// A Transport that writes what passes through it to a base station's log: every measurement
// handed to a subscriber ("rx", stamped with the clock when the base takes it in, before its
// own checks, so a replay applies the same accounting), and every pose and schedule it
// publishes ("tx"). Every poll of the base must go through it (its poll(), not the inner
// transport's), so each rx record names the poll that delivered it. Time-sync traffic is not
// logged: it sets the units' clocks, which the measurements' stamps already carry. The base station
// runs unchanged on top of it.
#pragma once

#include <memory>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/record/log.hpp"
#include "swarmloc/transport/transport.hpp"

namespace swarmloc::record {

class RecordingTransport : public transport::Transport {
 public:
  RecordingTransport(transport::Transport& inner, hal::Clock& clock, std::shared_ptr<LogWriter> log)
      : inner_(inner), clock_(clock), log_(std::move(log)) {}

  hal::Status publish(const transport::Message& message) override;
  hal::Status subscribe(transport::MessageKind kind, const std::string& unit,
                        transport::Handler handler) override;
  // Counts the polls: each rx record names the poll that handed it over.
  std::size_t poll(std::chrono::milliseconds max_wait) override {
    ++polls_;
    return inner_.poll(max_wait);
  }
  [[nodiscard]] bool connected() const override { return inner_.connected(); }
  [[nodiscard]] transport::TransportStats stats() const override { return inner_.stats(); }

  [[nodiscard]] const LogWriter& log() const { return *log_; }

 private:
  transport::Transport& inner_;
  hal::Clock& clock_;
  std::shared_ptr<LogWriter> log_;
  std::uint64_t polls_ = 0;
};

}  // namespace swarmloc::record
