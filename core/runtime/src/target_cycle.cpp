#include "swarmloc/runtime/target_cycle.hpp"

#include <algorithm>
#include <chrono>

namespace swarmloc::runtime {

std::string_view to_string(TargetPhase p) noexcept {
  switch (p) {
    case TargetPhase::search:
      return "search";
    case TargetPhase::acquire:
      return "acquire";
    case TargetPhase::measure:
      return "measure";
  }
  return "?";
}

TargetCycle::TargetCycle(std::vector<std::string> targets, VisitRules rules)
    : targets_(std::move(targets)),
      rules_(rules),
      timeout_(std::chrono::duration_cast<hal::Duration>(
          std::chrono::duration<double>(rules.timeout_s))) {}

void TargetCycle::fill_all(std::vector<std::size_t>& v) const {
  for (std::size_t i = 0; i < targets_.size(); ++i) v.push_back(i);
}

void TargetCycle::restart(std::size_t index, hal::TimePoint now) {
  if (active_.empty()) fill_all(active_);
  index %= targets_.size();
  auto it = std::find(active_.begin(), active_.end(), index);
  if (it == active_.end()) it = active_.begin();
  cycle_pos_ = static_cast<std::size_t>(it - active_.begin());
  target_ = *it;
  readings_ = 0;
  locked_ = 0;
  phase_ = TargetPhase::search;
  started_ = now;
  hinted_ = false;
}

std::size_t TargetCycle::next_in_cycle() const {
  return active_[(cycle_pos_ + 1) % active_.size()];
}

TargetCycle::Assignment TargetCycle::assign(const std::vector<transport::ScheduleSlot>& slots) {
  Assignment a;
  std::vector<std::size_t> wanted;
  for (const auto& slot : slots) {
    if (slot.target.empty()) continue;
    const auto named = std::find(targets_.begin(), targets_.end(), slot.target);
    if (named == targets_.end()) {
      a.unknown = true;  // no colour model for it: this unit cannot find it
      continue;
    }
    const auto i = static_cast<std::size_t>(named - targets_.begin());
    if (std::find(wanted.begin(), wanted.end(), i) == wanted.end()) wanted.push_back(i);
  }
  if (wanted.empty()) fill_all(wanted);
  auto sorted = [](std::vector<std::size_t> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  if (sorted(wanted) == sorted(active_)) return a;
  active_ = std::move(wanted);
  a.changed = true;
  if (auto it = std::find(active_.begin(), active_.end(), target_); it != active_.end()) {
    cycle_pos_ = static_cast<std::size_t>(it - active_.begin());  // the current visit goes on
  } else {
    a.visit_ended = true;
  }
  return a;
}

bool TargetCycle::observe(bool tracked, bool searching, bool centred) {
  if (!tracked) {
    locked_ = 0;
    if (searching) phase_ = TargetPhase::search;
    return false;
  }
  locked_ = centred ? locked_ + 1 : 0;
  if (locked_ >= rules_.lock_frames) {
    phase_ = TargetPhase::measure;
    return true;
  }
  if (phase_ != TargetPhase::measure || !centred) phase_ = TargetPhase::acquire;
  return false;
}

std::vector<std::string> TargetCycle::active_ids() const {
  std::vector<std::string> ids;
  for (std::size_t i : active_) ids.push_back(targets_[i]);
  return ids;
}

}  // namespace swarmloc::runtime
