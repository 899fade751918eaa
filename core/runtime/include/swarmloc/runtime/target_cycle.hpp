// Which target the unit looks at, and how far the visit has come: search, acquire
// (lock_frames centred detections in a row), then measure until K readings are published;
// a target not finished within the timeout is left for the next one. The cycle's order: all
// configured targets, or exactly those the base's schedule names (its assignment, core/base
// assignment.hpp), in the order named. A visit whose target stays named goes on; a schedule
// naming the same targets in another order changes nothing (the base re-ranks them by worth
// from one assignment to the next).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/transport/messages.hpp"

namespace swarmloc::runtime {

enum class TargetPhase : std::uint8_t { search, acquire, measure };
std::string_view to_string(TargetPhase p) noexcept;

struct VisitRules {
  int lock_frames = 3;           // centred detections in a row before measuring
  int readings_per_target = 10;  // K
  double timeout_s = 30.0;       // a visit's time limit
};

class TargetCycle {
 public:
  // `targets`: the configured target ids, in config order (at least one).
  TargetCycle(std::vector<std::string> targets, VisitRules rules);

  // A new visit of configured target `index` (modulo the count) from `now`; a target outside
  // the cycle: the cycle's first.
  void restart(std::size_t index, hal::TimePoint now);
  // The configured index of the cycle's next target after the current one.
  [[nodiscard]] std::size_t next_in_cycle() const;

  struct Assignment {
    bool unknown = false;      // a slot named a target with no colours configured
    bool changed = false;      // the cycle's set of targets changed
    bool visit_ended = false;  // ... and the current target is no longer in it
  };
  // The schedule's named targets become the cycle; none named (or none known): every target.
  // The caller restarts the visit when it ended.
  Assignment assign(const std::vector<transport::ScheduleSlot>& slots);

  // One detector frame: `tracked` (detected, controller tracking), `searching` (controller
  // sweeping), `centred` (bearing within the lock error). Moves the phase; returns whether
  // this frame's image is to be measured.
  bool observe(bool tracked, bool searching, bool centred);
  // A reading of this visit was published: whether the visit has its K.
  bool reading_published() { return ++readings_ >= rules_.readings_per_target; }
  [[nodiscard]] bool timed_out(hal::TimePoint now) const { return now - started_ > timeout_; }
  // The visit's search was given the base's pointing hint (once per visit).
  void mark_hinted() { hinted_ = true; }
  [[nodiscard]] bool hinted() const { return hinted_; }

  [[nodiscard]] std::size_t target() const { return target_; }
  [[nodiscard]] const std::string& target_id() const { return targets_[target_]; }
  [[nodiscard]] TargetPhase phase() const { return phase_; }
  [[nodiscard]] int readings() const { return readings_; }
  // Configured indices, the cycle's order (empty until the first restart or assignment).
  [[nodiscard]] const std::vector<std::size_t>& active() const { return active_; }
  [[nodiscard]] std::vector<std::string> active_ids() const;

 private:
  void fill_all(std::vector<std::size_t>& v) const;

  std::vector<std::string> targets_;
  VisitRules rules_;
  hal::Duration timeout_;
  std::vector<std::size_t> active_;
  std::size_t cycle_pos_ = 0;  // target_ == active_[cycle_pos_]
  std::size_t target_ = 0;
  TargetPhase phase_ = TargetPhase::search;
  hal::TimePoint started_{};
  int locked_ = 0;
  int readings_ = 0;
  bool hinted_ = false;
};

}  // namespace swarmloc::runtime
