#include "swarmloc/dynamixel/bus.hpp"

#include <algorithm>
#include <bitset>

namespace swarmloc::dxl {

using hal::ErrorKind;
using hal::make_error;

namespace {

std::string id_str(std::uint8_t id) {
  return id == kBroadcastId ? std::string("broadcast") : "ID " + std::to_string(id);
}

std::string ms_str(hal::Duration d) {
  const double ms = static_cast<double>(d.count()) / 1e6;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f ms", ms);
  return buf;
}

// Largest LEN a status packet with `params` parameters can have once stuffed.
std::size_t max_status_len(std::size_t params) {
  return 4 + params + params / 3 + 1;
}
// Wire size of such a packet (used for the timeout).
std::size_t status_wire_bytes(std::size_t params) {
  return 7 + max_status_len(params);
}

hal::Status check_id(std::uint8_t id, bool broadcast_ok) {
  if (id <= kMaxId || (broadcast_ok && id == kBroadcastId)) return {};
  return make_error(ErrorKind::invalid_argument, "servo ID " + std::to_string(id) +
                                                     " is not valid (0.." + std::to_string(kMaxId) +
                                                     (broadcast_ok ? " or 254 broadcast)" : ")"));
}

hal::Status check_unique(std::span<const std::uint8_t> ids, std::string_view what) {
  if (ids.empty())
    return make_error(ErrorKind::invalid_argument, std::string(what) + ": no IDs given");
  std::bitset<256> seen;
  for (auto id : ids) {
    SWARMLOC_TRY(check_id(id, false));
    if (seen.test(id))
      return make_error(ErrorKind::invalid_argument,
                        std::string(what) + ": ID " + std::to_string(id) + " appears twice");
    seen.set(id);
  }
  return {};
}

}  // namespace

hal::Status Reply::check() const {
  if (ok()) return {};
  return make_error(ErrorKind::protocol,
                    "servo ID " + std::to_string(id) + " refused: " + describe_error_byte(error));
}

Bus::Bus(hal::ByteStream& stream, hal::Clock& clock, BusOptions options)
    : stream_(stream), clock_(clock), options_(options) {
  tx_.reserve(64);
  params_.reserve(64);
}

void Bus::set_options(const BusOptions& options) {
  std::lock_guard lock(mutex_);
  options_ = options;
}

BusStats Bus::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

hal::Duration Bus::reply_window(std::size_t request_bytes, std::size_t reply_bytes,
                                std::size_t replies) const {
  if (options_.fixed_timeout) return *options_.fixed_timeout;
  return hal::Duration{wire_time_ns(request_bytes, options_.baud)} +
         static_cast<long>(replies) * options_.max_return_delay +
         hal::Duration{wire_time_ns(reply_bytes, options_.baud)} + options_.adapter_latency +
         options_.margin;
}

hal::TimePoint Bus::deadline_after_send(std::size_t reply_bytes, std::size_t replies) const {
  return last_send_time_ + reply_window(last_request_bytes_, reply_bytes, replies);
}

bool Bus::answers(Answer a) const noexcept {
  switch (a) {
    case Answer::ping_only:
      return true;
    case Answer::ping_read:
      return options_.status_return_level >= 1;
    case Answer::all:
      return options_.status_return_level >= 2;
  }
  return true;
}

void Bus::drain_if_needed() {
  if (!need_drain_) return;
  need_drain_ = false;
  // After a failed transaction a late reply may still be on its way; it must not be taken as
  // the answer to the next request. Discard input until the line has been quiet for one
  // reply slot (capped, so a babbling port cannot hold us here).
  const hal::Duration quiet = options_.max_return_delay + options_.adapter_latency +
                              options_.margin + hal::Duration{wire_time_ns(32, options_.baud)};
  const hal::TimePoint cap = clock_.now() + 4 * quiet;
  hal::TimePoint quiet_until = clock_.now() + quiet;
  for (;;) {
    const hal::TimePoint until = std::min(quiet_until, cap);
    auto r = stream_.read_some(rx_, until);
    const hal::TimePoint now = clock_.now();
    if (r) {
      stats_.drained_bytes += *r;
      quiet_until = now + quiet;
    } else if (r.error().kind != ErrorKind::timeout) {
      break;
    }
    if (now >= cap || (!r && now >= quiet_until)) break;
  }
}

hal::Status Bus::send(std::uint8_t id, Instruction ins, std::span<const std::uint8_t> params) {
  if (params.size() + 3 > kMaxPacketLength)
    return make_error(ErrorKind::invalid_argument,
                      std::string(to_string(ins)) + " packet would be " +
                          std::to_string(params.size() + 10) + " bytes, more than a servo accepts");
  drain_if_needed();
  // Anything still buffered is stale: it belongs to no request we are waiting for.
  if (options_.always_flush || !input_clean_ || parser_.buffered() > 0)
    SWARMLOC_TRY(stream_.flush_input());
  input_clean_ = false;
  parser_.clear();
  encode_instruction_into(tx_, id, ins, params);
  SWARMLOC_TRY(stream_.write(tx_));
  last_send_time_ = clock_.now();
  last_request_bytes_ = tx_.size();
  ++stats_.transactions;
  return {};
}

hal::Status Bus::read_more(hal::TimePoint deadline, bool& timed_out) {
  auto r = stream_.read_some(rx_, deadline);
  if (r) {
    parser_.feed(std::span<const std::uint8_t>(rx_.data(), *r));
    return {};
  }
  if (r.error().kind == ErrorKind::timeout) {
    timed_out = clock_.now() >= deadline;
    return {};
  }
  return std::move(r).error();
}

hal::Status Bus::collect(std::span<const Want> wants, std::vector<std::optional<Reply>>& got,
                         hal::TimePoint deadline, std::uint64_t& corrupt_seen) {
  const auto bad = [this] { return parser_.stats().crc_errors + parser_.stats().bad_headers; };
  const std::uint64_t bad_before = bad();
  std::size_t max_len = 3;
  for (const auto& w : wants) max_len = std::max(max_len, max_status_len(w.params));
  parser_.set_max_length(max_len);

  std::size_t remaining = 0;
  std::size_t min_bytes = 0;  // the shortest the awaited replies can be on the wire
  for (std::size_t i = 0; i < got.size(); ++i)
    if (!got[i]) {
      ++remaining;
      min_bytes += kMinStatusSize + wants[i].params;
    }
  // None of the replies can be complete before the request and their bytes have crossed the
  // wire: sleep until then instead of waking up for every fragment (matters for group reads).
  const hal::TimePoint earliest =
      last_send_time_ + hal::Duration{wire_time_ns(last_request_bytes_ + min_bytes, options_.baud)};
  // (A single reply comes in one piece on a healthy link: then the poll alone wakes us once.)
  if (remaining > 1 && clock_.now() + std::chrono::microseconds(50) < earliest)
    clock_.sleep_until(std::min(earliest, deadline));
  while (remaining > 0) {
    while (remaining > 0) {
      auto f = parser_.next();
      if (!f) break;
      if (f->instruction != static_cast<std::uint8_t>(Instruction::status) || f->body.empty()) {
        ++stats_.stray_packets;
        continue;
      }
      std::size_t i = 0;
      while (i < wants.size() && (wants[i].id != f->id || got[i])) ++i;
      if (i == wants.size()) {
        ++stats_.stray_packets;  // another ID, or a second answer
        continue;
      }
      decode_status_into(*f, scratch_);
      const bool refused = scratch_.params.empty() && scratch_.servo_error() != ServoError::none;
      if (scratch_.params.size() != wants[i].params && !refused) {
        ++stats_.stray_packets;  // right ID, wrong size: the late answer to another request
        continue;
      }
      got[i] = Reply{scratch_.id, scratch_.error, scratch_.params, true};
      --remaining;
    }
    if (remaining == 0 || clock_.now() >= deadline) break;
    bool timed_out = false;
    SWARMLOC_TRY(read_more(deadline, timed_out));
    if (timed_out) {
      // One last look at what is buffered, then give up.
      if (parser_.buffered() == 0) break;
    }
  }
  corrupt_seen = bad() - bad_before;
  stats_.corrupt_replies += corrupt_seen;
  return {};
}

hal::Error Bus::missing_error(std::uint8_t id, Instruction ins, std::uint64_t corrupt_seen,
                              hal::Duration waited) {
  if (corrupt_seen > 0)
    return make_error(ErrorKind::crc, "corrupt reply from " + id_str(id) + " to " +
                                          std::string(to_string(ins)) + " (" +
                                          std::to_string(corrupt_seen) +
                                          " packet(s) with a bad CRC or header)");
  return make_error(ErrorKind::timeout, "no reply from " + id_str(id) + " to " +
                                            std::string(to_string(ins)) + " within " +
                                            ms_str(waited));
}

hal::Result<Reply> Bus::transact(std::uint8_t id, Instruction ins,
                                 std::span<const std::uint8_t> params, std::size_t reply_params,
                                 Answer answered_at) {
  std::optional<hal::Error> last;
  const int attempts = 1 + std::max(0, options_.retries);
  for (int attempt = 0; attempt < attempts; ++attempt) {
    if (attempt > 0) ++stats_.retries;
    SWARMLOC_TRY(send(id, ins, params));
    if (id == kBroadcastId || !answers(answered_at)) return Reply{id, 0, {}, false};
    const Want want{id, reply_params};
    const std::uint64_t strays_before = stats_.stray_packets;
    std::vector<std::optional<Reply>> got(1);
    std::uint64_t corrupt = 0;
    const auto deadline = deadline_after_send(status_wire_bytes(reply_params), 1);
    SWARMLOC_TRY(collect({&want, 1}, got, deadline, corrupt));
    if (got[0]) {
      // The servo saw our packet corrupted: sending it again is safe and usually works.
      if (got[0]->servo_error() == ServoError::crc && attempt + 1 < attempts) {
        last = make_error(ErrorKind::crc, "servo " + id_str(id) + " received a corrupt " +
                                              std::string(to_string(ins)) + " packet");
        continue;
      }
      input_clean_ =
          corrupt == 0 && stats_.stray_packets == strays_before && parser_.buffered() == 0;
      return std::move(*got[0]);
    }
    need_drain_ = true;
    last = missing_error(id, ins, corrupt, deadline - last_send_time_);
    if (last->kind == ErrorKind::timeout) ++stats_.timeouts;
  }
  if (attempts > 1) last->message += " (" + std::to_string(attempts) + " attempts)";
  return std::move(*last);
}

hal::Result<PingInfo> Bus::ping(std::uint8_t id) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_id(id, false));
  SWARMLOC_TRY_ASSIGN(auto r, transact(id, Instruction::ping, {}, 3, Answer::ping_only));
  if (r.data.size() != 3) return r.check().error();
  return PingInfo{id, static_cast<std::uint16_t>(get_le({r.data.data(), 2})), r.data[2], r.error};
}

hal::Result<std::vector<PingInfo>> Bus::scan(std::uint8_t max_id) {
  std::lock_guard lock(mutex_);
  if (max_id > kMaxId)
    return make_error(ErrorKind::invalid_argument, "scan: max ID " + std::to_string(max_id) +
                                                       " is above " + std::to_string(kMaxId));
  std::vector<PingInfo> found;
  std::bitset<256> seen;
  const int attempts = 1 + std::max(0, options_.retries);
  for (int attempt = 0; attempt < attempts; ++attempt) {
    if (attempt > 0) ++stats_.retries;
    SWARMLOC_TRY(send(kBroadcastId, Instruction::ping, {}));
    // Each servo answers in its own slot, in ID order: wait for all slots up to max_id.
    const std::size_t slots = static_cast<std::size_t>(max_id) + 1;
    // A ping reply is always 14 bytes (model and firmware never need stuffing).
    const auto deadline = deadline_after_send(slots * 14, slots);
    parser_.set_max_length(max_status_len(3));
    const std::uint64_t bad_before = parser_.stats().crc_errors + parser_.stats().bad_headers;
    for (;;) {
      while (auto f = parser_.next()) {
        if (f->instruction != static_cast<std::uint8_t>(Instruction::status)) continue;
        decode_status_into(*f, scratch_);
        if (scratch_.params.size() != 3 || seen.test(f->id)) {
          ++stats_.stray_packets;
          continue;
        }
        seen.set(f->id);
        found.push_back(PingInfo{f->id,
                                 static_cast<std::uint16_t>(get_le({scratch_.params.data(), 2})),
                                 scratch_.params[2], scratch_.error});
      }
      if (clock_.now() >= deadline) break;
      bool timed_out = false;
      SWARMLOC_TRY(read_more(deadline, timed_out));
      if (timed_out && parser_.buffered() == 0) break;
    }
    const std::uint64_t corrupt =
        parser_.stats().crc_errors + parser_.stats().bad_headers - bad_before;
    stats_.corrupt_replies += corrupt;
    if (corrupt == 0) break;  // a corrupt answer means someone may be missing: ask again
    need_drain_ = true;
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  return found;
}

hal::Result<Reply> Bus::read(std::uint8_t id, std::uint16_t address, std::uint16_t length) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_id(id, false));  // a broadcast Read is never answered
  if (length == 0 || length > kMaxPacketLength - 8)
    return make_error(ErrorKind::invalid_argument, "read length " + std::to_string(length) +
                                                       " is outside 1.." +
                                                       std::to_string(kMaxPacketLength - 8));
  params_.clear();
  put_u16(params_, address);
  put_u16(params_, length);
  return transact(id, Instruction::read, params_, length, Answer::ping_read);
}

hal::Result<Reply> Bus::write(std::uint8_t id, std::uint16_t address,
                              std::span<const std::uint8_t> data) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_id(id, true));
  if (data.empty()) return make_error(ErrorKind::invalid_argument, "write of zero bytes");
  params_.clear();
  put_u16(params_, address);
  params_.insert(params_.end(), data.begin(), data.end());
  return transact(id, Instruction::write, params_, 0, Answer::all);
}

hal::Result<Reply> Bus::reg_write(std::uint8_t id, std::uint16_t address,
                                  std::span<const std::uint8_t> data) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_id(id, true));
  if (data.empty()) return make_error(ErrorKind::invalid_argument, "reg write of zero bytes");
  params_.clear();
  put_u16(params_, address);
  params_.insert(params_.end(), data.begin(), data.end());
  return transact(id, Instruction::reg_write, params_, 0, Answer::all);
}

hal::Result<Reply> Bus::action(std::uint8_t id) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_id(id, true));
  return transact(id, Instruction::action, {}, 0, Answer::all);
}

hal::Result<Reply> Bus::reboot(std::uint8_t id) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_id(id, true));
  return transact(id, Instruction::reboot, {}, 0, Answer::all);
}

hal::Result<Reply> Bus::factory_reset(std::uint8_t id, ResetMode mode) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_id(id, true));
  if (id == kBroadcastId && mode == ResetMode::all)
    return make_error(ErrorKind::invalid_argument,
                      "factory reset of everything (0xFF) to the broadcast ID is ignored by "
                      "X-series servos; reset one ID at a time");
  const std::uint8_t p = static_cast<std::uint8_t>(mode);
  return transact(id, Instruction::factory_reset, {&p, 1}, 0, Answer::all);
}

hal::Result<Reply> Bus::clear_multi_turn(std::uint8_t id) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_id(id, true));
  static constexpr std::uint8_t kParams[] = {0x01, 0x44, 0x58, 0x4C, 0x22};  // 1, "DXL\""
  return transact(id, Instruction::clear, kParams, 0, Answer::all);
}

// GCC 12 reports a false maybe-uninitialized inside std::variant's move constructor when an
// IdResult is pushed; the variant always holds an initialised alternative.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
hal::Result<std::vector<IdResult>> Bus::group_read(Instruction ins,
                                                   std::vector<BulkReadItem> items) {
  const bool fast = ins == Instruction::fast_sync_read;
  const bool bulk = ins == Instruction::bulk_read;
  std::vector<IdResult> results;
  results.reserve(items.size());
  for (const auto& it : items) results.push_back(IdResult{it.id, Reply{it.id, 0, {}, false}});
  std::vector<std::size_t> pending(items.size());
  for (std::size_t i = 0; i < pending.size(); ++i) pending[i] = i;

  const int attempts = 1 + std::max(0, options_.retries);
  for (int attempt = 0; attempt < attempts && !pending.empty(); ++attempt) {
    if (attempt > 0) ++stats_.retries;
    params_.clear();
    if (!bulk) {
      put_u16(params_, items[0].address);
      put_u16(params_, items[0].length);
    }
    std::vector<Want> wants;
    wants.reserve(pending.size());
    std::size_t reply_bytes = 0;
    for (auto i : pending) {
      params_.push_back(items[i].id);
      if (bulk) {
        put_u16(params_, items[i].address);
        put_u16(params_, items[i].length);
      }
      wants.push_back(Want{items[i].id, items[i].length});
      reply_bytes += fast ? items[i].length + 4 : status_wire_bytes(items[i].length);
    }
    SWARMLOC_TRY(send(kBroadcastId, ins, params_));
    if (fast) reply_bytes += 8;
    std::vector<std::optional<Reply>> got(wants.size());
    std::uint64_t corrupt = 0;
    const std::uint64_t strays_before = stats_.stray_packets;
    const auto deadline = deadline_after_send(reply_bytes, wants.size());
    if (fast)
      SWARMLOC_TRY(collect_fast(wants, items[0].length, got, deadline, corrupt));
    else
      SWARMLOC_TRY(collect(wants, got, deadline, corrupt));

    std::vector<std::size_t> still;
    for (std::size_t k = 0; k < pending.size(); ++k) {
      const std::size_t i = pending[k];
      if (got[k] && !(got[k]->servo_error() == ServoError::crc && attempt + 1 < attempts)) {
        results[i].reply = std::move(*got[k]);
        continue;
      }
      if (got[k]) {
        results[i].reply = make_error(ErrorKind::crc, "servo ID " + std::to_string(items[i].id) +
                                                          " received a corrupt " +
                                                          std::string(to_string(ins)) + " packet");
      } else {
        results[i].reply = missing_error(items[i].id, ins, corrupt, deadline - last_send_time_);
        if (results[i].reply.error().kind == ErrorKind::timeout) ++stats_.timeouts;
        need_drain_ = true;
      }
      still.push_back(i);
    }
    input_clean_ = still.empty() && corrupt == 0 && stats_.stray_packets == strays_before &&
                   parser_.buffered() == 0;
    pending = std::move(still);
  }
  return results;
}
#pragma GCC diagnostic pop

hal::Status Bus::collect_fast(std::span<const Want> wants, std::uint16_t length,
                              std::vector<std::optional<Reply>>& got, hal::TimePoint deadline,
                              std::uint64_t& corrupt_seen) {
  const auto bad = [this] { return parser_.stats().crc_errors + parser_.stats().bad_headers; };
  const std::uint64_t bad_before = bad();
  const std::size_t slot = static_cast<std::size_t>(length) + 4;  // ERR ID DATA CRC
  parser_.set_max_length(1 + wants.size() * slot);
  bool done = false;
  while (!done) {
    while (auto f = parser_.next()) {
      if (f->id != kBroadcastId ||
          f->instruction != static_cast<std::uint8_t>(Instruction::status) ||
          (f->body.size() + 2) % slot != 0) {
        ++stats_.stray_packets;
        continue;
      }
      // The Fast reply is not stuffed. Every slot but the last carries the running CRC of all
      // bytes from the first FF up to it (the last one's is the packet CRC, already checked).
      const std::size_t n = (f->body.size() + 2) / slot;
      std::uint16_t crc = crc16(f->raw.first(8));
      bool intact = true;
      std::vector<std::pair<std::size_t, Reply>> slots;
      for (std::size_t k = 0; k < n && intact; ++k) {
        const auto s = f->body.subspan(k * slot, std::min(slot, f->body.size() - k * slot));
        const std::uint8_t err = s[0];
        const std::uint8_t sid = s[1];
        if (k + 1 < n) {
          crc = crc16(s.first(slot - 2), crc);
          if (crc != static_cast<std::uint16_t>(s[slot - 2] | (s[slot - 1] << 8))) intact = false;
          crc = crc16(s.subspan(slot - 2, 2), crc);
        }
        std::size_t i = 0;
        while (i < wants.size() && wants[i].id != sid) ++i;
        if (i == wants.size()) {
          intact = false;
          break;
        }
        slots.emplace_back(i, Reply{sid, err, {s.begin() + 2, s.begin() + 2 + length}, true});
      }
      if (!intact) {
        ++stats_.corrupt_replies;
        ++corrupt_seen;
        continue;
      }
      for (auto& [i, r] : slots)
        if (!got[i]) got[i] = std::move(r);
      done = true;
      break;
    }
    if (done || clock_.now() >= deadline) break;
    bool timed_out = false;
    SWARMLOC_TRY(read_more(deadline, timed_out));
    if (timed_out && parser_.buffered() == 0) break;
  }
  corrupt_seen += bad() - bad_before;
  stats_.corrupt_replies += bad() - bad_before;
  return {};
}

hal::Result<std::vector<IdResult>> Bus::sync_read(std::uint16_t address, std::uint16_t length,
                                                  std::span<const std::uint8_t> ids) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_unique(ids, "sync read"));
  if (length == 0) return make_error(ErrorKind::invalid_argument, "sync read of zero bytes");
  std::vector<BulkReadItem> items;
  for (auto id : ids) items.push_back({id, address, length});
  return group_read(Instruction::sync_read, std::move(items));
}

hal::Result<std::vector<IdResult>> Bus::fast_sync_read(std::uint16_t address, std::uint16_t length,
                                                       std::span<const std::uint8_t> ids) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(check_unique(ids, "fast sync read"));
  if (length == 0) return make_error(ErrorKind::invalid_argument, "fast sync read of zero bytes");
  std::vector<BulkReadItem> items;
  for (auto id : ids) items.push_back({id, address, length});
  return group_read(Instruction::fast_sync_read, std::move(items));
}

hal::Result<std::vector<IdResult>> Bus::bulk_read(std::span<const BulkReadItem> items) {
  std::lock_guard lock(mutex_);
  std::vector<std::uint8_t> ids;
  for (const auto& it : items) {
    ids.push_back(it.id);
    if (it.length == 0)
      return make_error(ErrorKind::invalid_argument,
                        "bulk read: zero length for ID " + std::to_string(it.id));
  }
  SWARMLOC_TRY(check_unique(ids, "bulk read"));  // an ID may appear only once (e-manual)
  return group_read(Instruction::bulk_read, {items.begin(), items.end()});
}

hal::Status Bus::sync_write(std::uint16_t address, std::uint16_t length,
                            std::span<const SyncWriteItem> items) {
  std::lock_guard lock(mutex_);
  std::vector<std::uint8_t> ids;
  for (const auto& it : items) ids.push_back(it.id);
  SWARMLOC_TRY(check_unique(ids, "sync write"));
  if (length == 0) return make_error(ErrorKind::invalid_argument, "sync write of zero bytes");
  params_.clear();
  put_u16(params_, address);
  put_u16(params_, length);
  for (const auto& it : items) {
    if (it.data.size() != length)
      return make_error(ErrorKind::invalid_argument, "sync write: ID " + std::to_string(it.id) +
                                                         " has " + std::to_string(it.data.size()) +
                                                         " bytes, the item has " +
                                                         std::to_string(length));
    params_.push_back(it.id);
    params_.insert(params_.end(), it.data.begin(), it.data.end());
  }
  SWARMLOC_TRY(send(kBroadcastId, Instruction::sync_write, params_));
  input_clean_ = true;  // never answered (e-manual: no status packet for Sync Write)
  return {};
}

hal::Status Bus::bulk_write(std::span<const BulkWriteItem> items) {
  std::lock_guard lock(mutex_);
  std::vector<std::uint8_t> ids;
  for (const auto& it : items) ids.push_back(it.id);
  SWARMLOC_TRY(check_unique(ids, "bulk write"));
  params_.clear();
  for (const auto& it : items) {
    if (it.data.empty())
      return make_error(ErrorKind::invalid_argument,
                        "bulk write: no data for ID " + std::to_string(it.id));
    params_.push_back(it.id);
    put_u16(params_, it.address);
    put_u16(params_, static_cast<std::uint16_t>(it.data.size()));
    params_.insert(params_.end(), it.data.begin(), it.data.end());
  }
  SWARMLOC_TRY(send(kBroadcastId, Instruction::bulk_write, params_));
  input_clean_ = true;  // never answered
  return {};
}

}  // namespace swarmloc::dxl
