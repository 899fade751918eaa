#include "swarmloc/timesync/swarm_time.hpp"

#include <fmt/format.h>

#include <cmath>

namespace swarmloc::timesync {

namespace {
using hal::ErrorKind;
// Requests still waiting for their reply; an older one's reply is too late to be any use.
constexpr std::size_t kMaxPending = 16;
}  // namespace

std::string_view to_string(SyncState s) noexcept {
  switch (s) {
    case SyncState::waiting:
      return "waiting";
    case SyncState::synced:
      return "synced";
    case SyncState::stale:
      return "stale";
  }
  return "?";
}

std::string_view to_string(TimeSource source) noexcept {
  return config::name_of(kTimeSources, source);
}

hal::Status TimeSyncConfig::validate(std::string_view where) const {
  auto bad = [&](std::string_view key, std::string_view why) {
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}.time.{}: {}", where, key, why));
  };
  if (!(period_s >= 0.05 && period_s <= 60)) return bad("period_s", "must be in [0.05, 60]");
  if (!(fast_period_s >= 0.01 && fast_period_s <= period_s))
    return bad("fast_period_s", "must be in [0.01, period_s]");
  if (!(warmup_period_s >= fast_period_s && warmup_period_s <= period_s))
    return bad("warmup_period_s", "must be in [fast_period_s, period_s]");
  if (!(stale_after_s >= 2 * period_s && stale_after_s <= 86400))
    return bad("stale_after_s", "must be at least 2 x period_s and at most 86400 s");
  if (!(max_error_ms > 0 && max_error_ms <= 60000))
    return bad("max_error_ms", "must be in (0, 60000] ms");
  if (fit.min_samples < 1 || fit.min_samples > fit.window)
    return bad("min_samples", fmt::format("must be in 1..{}", fit.window));
  return {};
}

// ---- in band -----------------------------------------------------------------------------

InBandTimeSync::InBandTimeSync(TimeSyncConfig config, std::string unit, std::uint64_t epoch,
                               transport::Transport& transport, hal::Clock& clock,
                               std::function<void(const std::string&)> notice)
    : config_(std::move(config)),
      unit_(std::move(unit)),
      epoch_(epoch),
      transport_(transport),
      clock_(clock),
      notice_(notice ? std::move(notice) : [](const std::string&) {}),
      sync_(config_.fit) {}

hal::Status InBandTimeSync::subscribe() {
  return transport_.subscribe(
      transport::MessageKind::time_reply, unit_,
      [this](const transport::Message& m) { on_reply(std::get<transport::TimeReply>(m)); });
}

hal::TimePoint InBandTimeSync::step(hal::TimePoint now) {
  if (now < next_request_) return next_request_;
  transport::TimeRequest q;
  q.sync = report(now);
  const auto swarm = q.sync.synced ? to_swarm(now) : std::nullopt;
  q.header = {unit_, epoch_, seq_, swarm ? std::max(0.0, *swarm) : 0.0, {}};
  // t1 as close to the hand-over as the transport allows: nothing of this unit's work between.
  const hal::TimePoint t1 = clock_.now();
  if (transport_.publish(q)) {
    pending_[seq_] = t1;
    while (pending_.size() > kMaxPending) pending_.erase(pending_.begin());
    ++counters_.requests;
  }
  ++seq_;
  next_request_ = now + std::chrono::duration_cast<hal::Duration>(
                            std::chrono::duration<double>(config_.pace().next_s(sync_)));
  return next_request_;
}

void InBandTimeSync::on_reply(const transport::TimeReply& r) {
  const hal::TimePoint t4 =
      r.header.received != hal::TimePoint{} ? r.header.received : clock_.now();
  auto p = pending_.find(r.request_seq);
  if (r.request_epoch != epoch_ || p == pending_.end()) {
    ++counters_.unmatched;
    return;
  }
  const hal::TimePoint t1 = p->second;
  pending_.erase(pending_.begin(), std::next(p));  // older ones' replies were lost or are late
  ++counters_.replies;
  if (base_epoch_ != 0 && r.header.epoch != base_epoch_) {
    // A new run of the base: its clock may be another machine's or a rebooted one's.
    ++counters_.base_restarts;
    sync_.reset();
    notice_(fmt::format("base restarted (epoch {} -> {}): time sync starts again", base_epoch_,
                        r.header.epoch));
  }
  base_epoch_ = r.header.epoch;
  const SyncSample s{seconds_of(t1), r.t2, r.header.t, seconds_of(t4)};
  switch (sync_.add(s)) {
    case SampleVerdict::accepted:
      ++counters_.accepted;
      break;
    case SampleVerdict::step:
      ++counters_.accepted;
      ++counters_.steps;
      notice_(fmt::format("the base's clock stepped: time sync refitted (offset now {:.6f} s)",
                          sync_.offset_at(s.midpoint())));
      break;
    default:
      ++counters_.rejected;
      break;
  }
}

SyncState InBandTimeSync::state(hal::TimePoint now) const {
  if (!sync_.synced()) return SyncState::waiting;
  const auto newest = sync_.newest_accepted();
  if (newest && seconds_of(now) - *newest > config_.stale_after_s) return SyncState::stale;
  return SyncState::synced;
}

std::optional<double> InBandTimeSync::to_swarm(hal::TimePoint local) const {
  return sync_.to_reference(seconds_of(local));
}

std::optional<hal::TimePoint> InBandTimeSync::to_local(double swarm_s) const {
  const auto c = sync_.to_client(swarm_s);
  if (!c) return std::nullopt;
  return time_point_of(*c);
}

transport::SyncReport InBandTimeSync::report(hal::TimePoint now) const {
  transport::SyncReport r;
  const double t = seconds_of(now);
  r.synced = state(now) == SyncState::synced;
  r.offset_s = sync_.offset_at(t);
  r.sigma_s = sync_.sigma_at(t);
  r.rtt_s = sync_.newest_delay();
  r.drift_ppm = sync_.drift_ppm();
  const auto newest = sync_.newest_accepted();
  r.age_s = newest ? std::max(0.0, t - *newest) : 0.0;
  r.samples = sync_.samples();
  return r;
}

std::string InBandTimeSync::describe(hal::TimePoint now) const {
  const auto r = report(now);
  switch (state(now)) {
    case SyncState::waiting:
      if (counters_.replies == 0)
        return fmt::format(
            "waiting for time sync with base: no reply yet to {} time request(s) (is `swarmloc "
            "base` running "
            "for this swarm, and can this unit reach it?)",
            counters_.requests);
      return fmt::format("waiting for time sync with base: {} of {} samples", r.samples,
                         config_.fit.min_samples);
    case SyncState::stale:
      return fmt::format("time sync stale: no good reply from the base for {:.0f} s", r.age_s);
    case SyncState::synced:
      break;
  }
  return fmt::format(
      "time synced with base: offset {:+.6f} s ± {:.3f} ms, round trip {:.1f} ms, drift {:+.1f} "
      "ppm",
      r.offset_s, r.sigma_s * 1e3, r.rtt_s * 1e3, r.drift_ppm);
}

// ---- system ------------------------------------------------------------------------------

SystemTimeSource::SystemTimeSource(TimeSyncConfig config, hal::Clock& local,
                                   const hal::Clock& realtime, KernelClockReader kernel)
    : config_(std::move(config)), local_(local), realtime_(realtime), kernel_(std::move(kernel)) {}

hal::TimePoint SystemTimeSource::step(hal::TimePoint now) {
  if (now < next_check_) return next_check_;
  auto s = kernel_();
  ++counters_.requests;
  if (s) {
    status_ = *s;
    status_error_.clear();
  } else {
    status_.reset();
    status_error_ = s.error().describe();
  }
  next_check_ = now + std::chrono::seconds(1);
  return next_check_;
}

SyncState SystemTimeSource::state(hal::TimePoint) const {
  if (!status_ || !status_->synchronized || status_->max_error_s * 1e3 > config_.max_error_ms)
    return SyncState::waiting;
  return SyncState::synced;
}

double SystemTimeSource::offset_s() const {
  return seconds_of(realtime_.now()) - seconds_of(local_.now());
}

std::optional<double> SystemTimeSource::to_swarm(hal::TimePoint local) const {
  return seconds_of(local) + offset_s();
}

std::optional<hal::TimePoint> SystemTimeSource::to_local(double swarm_s) const {
  return time_point_of(swarm_s - offset_s());
}

transport::SyncReport SystemTimeSource::report(hal::TimePoint now) const {
  transport::SyncReport r;
  r.synced = state(now) == SyncState::synced;
  r.offset_s = offset_s();
  if (status_) {
    r.sigma_s = status_->est_error_s;
    r.drift_ppm = status_->freq_ppm;
  }
  return r;
}

std::string SystemTimeSource::describe(hal::TimePoint now) const {
  if (!status_)
    return "waiting for the system clock: " +
           (status_error_.empty() ? std::string("not read yet") : status_error_);
  if (!status_->synchronized)
    return "waiting for the system clock: the kernel reports it unsynchronized (is "
           "chrony/ntpd/phc2sys running and locked?)";
  if (state(now) != SyncState::synced)
    return fmt::format(
        "waiting for the system clock: its max error {:.1f} ms exceeds time.max_error_ms {:.1f}",
        status_->max_error_s * 1e3, config_.max_error_ms);
  return fmt::format("system clock synchronized: est. error {:.3f} ms, max {:.1f} ms",
                     status_->est_error_s * 1e3, status_->max_error_s * 1e3);
}

}  // namespace swarmloc::timesync
