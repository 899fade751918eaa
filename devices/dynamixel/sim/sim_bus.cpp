#include "swarmloc/dynamixel/sim/sim_bus.hpp"

#include <algorithm>

namespace swarmloc::dxl::sim {

SimXl430& SimBus::add(std::uint8_t id) {
  std::lock_guard lock(mutex_);
  auto& s = servos_[id];
  s = std::make_unique<SimXl430>(id);
  return *s;
}

SimXl430* SimBus::servo(std::uint8_t id) {
  std::lock_guard lock(mutex_);
  auto it = servos_.find(id);
  return it == servos_.end() ? nullptr : it->second.get();
}

void SimBus::remove(std::uint8_t id) {
  std::lock_guard lock(mutex_);
  servos_.erase(id);
}

std::vector<std::uint8_t> SimBus::ids() const {
  std::lock_guard lock(mutex_);
  std::vector<std::uint8_t> out;
  for (const auto& [id, s] : servos_) out.push_back(id);
  return out;
}

void SimBus::advance_to(hal::TimePoint t) {
  std::lock_guard lock(mutex_);
  for (auto& [id, s] : servos_) s->advance_to(t);
}

bool SimBus::hears(const SimXl430& s, std::uint32_t line_baud) const {
  return line_baud == 0 || s.baud() == line_baud;
}

std::vector<TimedBytes> SimBus::receive(std::span<const std::uint8_t> bytes, hal::TimePoint t,
                                        std::uint32_t line_baud) {
  std::lock_guard lock(mutex_);
  std::vector<TimedBytes> out;
  parser_.feed(bytes);
  while (auto f = parser_.next()) {
    if (f->instruction == static_cast<std::uint8_t>(Instruction::status)) continue;
    dispatch(*f, t, line_baud, out);
  }
  // A Write to ID (7) moves the servo to its new address.
  for (auto it = servos_.begin(); it != servos_.end();) {
    if (it->second->id() != it->first) {
      auto s = std::move(it->second);
      it = servos_.erase(it);
      const std::uint8_t nid = s->id();
      servos_[nid] = std::move(s);
      it = servos_.begin();
    } else {
      ++it;
    }
  }
  return out;
}

namespace {

// The status packets one instruction draws. The bus is half-duplex: they follow each other,
// each after its servo's Return Delay Time, each taking its wire time at the servo's baud rate.
class Replies {
 public:
  Replies(hal::TimePoint t, std::vector<TimedBytes>& out) : cursor_(t), out_(out) {}
  void emit(SimXl430& s, SimReply r) {
    cursor_ += r.delay;
    cursor_ += hal::Duration{wire_time_ns(r.bytes.size(), s.baud())};
    out_.push_back(TimedBytes{cursor_, std::move(r.bytes)});
  }

 private:
  hal::TimePoint cursor_;
  std::vector<TimedBytes>& out_;
};

std::uint16_t u16_at(std::span<const std::uint8_t> p, std::size_t i) {
  return static_cast<std::uint16_t>(p[i] | (p[i + 1] << 8));
}

// Fast Sync Read's one combined packet, not stuffed; each slot but the last is followed by the
// running CRC of everything from the first header byte (LEN included, so LEN comes first).
std::vector<std::uint8_t> fast_sync_status(const std::vector<std::vector<std::uint8_t>>& slots) {
  std::size_t l = 1 + 2;  // instruction + final CRC
  for (const auto& sl : slots) l += sl.size();
  l += 2 * (slots.size() - 1);
  std::vector<std::uint8_t> raw{0xFF,
                                0xFF,
                                0xFD,
                                0x00,
                                kBroadcastId,
                                static_cast<std::uint8_t>(l & 0xFF),
                                static_cast<std::uint8_t>(l >> 8),
                                static_cast<std::uint8_t>(Instruction::status)};
  for (std::size_t k = 0; k < slots.size(); ++k) {
    if (k > 0) put_u16(raw, crc16(raw));
    raw.insert(raw.end(), slots[k].begin(), slots[k].end());
  }
  put_u16(raw, crc16(raw));
  return raw;
}

// Sync Read, Fast Sync Read and Bulk Read (broadcast only): the addressed servos that
// `usable` names answer.
template <class Usable>
void group_read(Instruction ins, std::span<const std::uint8_t> p, hal::TimePoint t, Usable& usable,
                Replies& replies) {
  if (ins == Instruction::bulk_read) {
    for (std::size_t i = 0; i + 5 <= p.size(); i += 5)
      if (auto* s = usable(p[i]))
        if (auto r = s->handle_group_read(u16_at(p, i + 1), u16_at(p, i + 3), t))
          replies.emit(*s, std::move(*r));
    return;
  }
  if (p.size() < 5) return;
  const std::uint16_t addr = u16_at(p, 0), len = u16_at(p, 2);
  if (ins == Instruction::sync_read) {
    for (std::size_t i = 4; i < p.size(); ++i)
      if (auto* s = usable(p[i]))
        if (auto r = s->handle_group_read(addr, len, t)) replies.emit(*s, std::move(*r));
    return;
  }
  SimXl430* first = nullptr;
  std::vector<std::vector<std::uint8_t>> slots;
  for (std::size_t i = 4; i < p.size(); ++i) {
    auto* s = usable(p[i]);
    if (!s) continue;
    auto slot = s->fast_slot(addr, len, t);
    if (!slot) continue;
    if (!first) first = s;
    slots.push_back(std::move(*slot));
  }
  if (!first) return;
  replies.emit(*first, SimReply{fast_sync_status(slots), first->return_delay()});
}

// Sync Write and Bulk Write (broadcast only): the addressed servos that `usable` names apply
// their part; none answers.
template <class Usable>
void group_write(Instruction ins, std::span<const std::uint8_t> p, Usable& usable) {
  if (ins == Instruction::sync_write) {
    if (p.size() < 4) return;
    const std::uint16_t addr = u16_at(p, 0), len = u16_at(p, 2);
    for (std::size_t i = 4; len > 0 && i + 1 + len <= p.size(); i += 1 + len)
      if (auto* s = usable(p[i])) s->apply_group_write(addr, p.subspan(i + 1, len));
    return;
  }
  for (std::size_t i = 0; i + 5 <= p.size();) {
    const std::uint16_t addr = u16_at(p, i + 1), len = u16_at(p, i + 3);
    if (i + 5 + len > p.size()) return;
    if (auto* s = usable(p[i])) s->apply_group_write(addr, p.subspan(i + 5, len));
    i += 5 + len;
  }
}

}  // namespace

void SimBus::dispatch(const FrameView& f, hal::TimePoint t, std::uint32_t line_baud,
                      std::vector<TimedBytes>& out) {
  unstuff_into(f.body, unstuffed_);
  const std::span<const std::uint8_t> p = unstuffed_;
  const auto ins = static_cast<Instruction>(f.instruction);
  const bool broadcast = f.id == kBroadcastId;
  for (auto& [id, s] : servos_) s->advance_to(t);

  Replies replies(t, out);
  auto usable = [&](std::uint8_t id) -> SimXl430* {
    auto it = servos_.find(id);
    if (it == servos_.end() || !hears(*it->second, line_baud) || !it->second->responsive(t))
      return nullptr;
    return it->second.get();
  };

  switch (ins) {
    case Instruction::sync_read:
    case Instruction::fast_sync_read:
    case Instruction::bulk_read:
      if (broadcast) group_read(ins, p, t, usable, replies);
      return;
    case Instruction::sync_write:
    case Instruction::bulk_write:
      if (broadcast) group_write(ins, p, usable);
      return;
    default:
      break;
  }
  if (broadcast) {
    // Broadcast: every servo executes; only Ping is answered, in ID order.
    for (auto& [id, s] : servos_) {
      if (!hears(*s, line_baud) || !s->responsive(t)) continue;
      if (auto r = s->handle(ins, true, p, t)) replies.emit(*s, std::move(*r));
    }
    return;
  }
  if (auto* s = usable(f.id))
    if (auto r = s->handle(ins, false, p, t)) replies.emit(*s, std::move(*r));
}

}  // namespace swarmloc::dxl::sim
