#include "swarmloc/runtime/unit_runtime.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include "swarmloc/camera/camera.hpp"
#include "swarmloc/dynamixel/angle.hpp"
#include "swarmloc/hal/linux/kernel_clock.hpp"
#include "swarmloc/vision/image.hpp"

namespace swarmloc::runtime {

namespace {

using namespace std::chrono_literals;
using hal::ErrorKind;

hal::Duration period_of(double hz) {
  return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(1.0 / hz));
}

// A pending image waits at most this long for the LiDAR sample after it (two 20 Hz periods
// plus the acquisition time); older ones are dropped as "no data".
constexpr hal::Duration kPendingLimit = 300ms;
// Consecutive encoder read failures before the unit declares a device error.
constexpr int kEncoderFailuresForError = 5;
// While the unit cannot measure for want of time sync or a schedule, it says why this often.
constexpr hal::Duration kWaitingReminder = 30s;
// Synced but no schedule slot for this long: the LiDAR is held and the log says so.
constexpr hal::Duration kNoScheduleGrace = 5s;

hal::Result<timesync::KernelClock> kernel_clock() {
  auto s = hal::sys::read_kernel_clock_status();
  if (!s) return std::move(s).error();
  return timesync::KernelClock{s->synchronized, s->max_error_s, s->est_error_s, s->freq_ppm};
}

}  // namespace

std::string_view to_string(State s) noexcept {
  switch (s) {
    case State::unconfigured: return "unconfigured";
    case State::inactive: return "inactive";
    case State::active: return "active";
    case State::error: return "error";
    case State::finished: return "finished";
  }
  return "?";
}

std::string_view to_string(TargetPhase p) noexcept {
  switch (p) {
    case TargetPhase::search: return "search";
    case TargetPhase::acquire: return "acquire";
    case TargetPhase::measure: return "measure";
  }
  return "?";
}

UnitRuntime::UnitRuntime(UnitConfig config, UnitDevices devices, transport::Transport& transport, hal::Clock& clock,
                         LogSink log)
    : config_(std::move(config)),
      devices_(devices),
      transport_(transport),
      clock_(clock),
      log_(log ? std::move(log) : null_sink()),
      angles_(config_.zero_step) {}

UnitRuntime::~UnitRuntime() { stop(); }

void UnitRuntime::log(LogLevel level, const std::string& line) const { log_(level, config_.unit, line); }

void UnitRuntime::transition(State to, std::string_view why) {
  log(to == State::error ? LogLevel::warn : LogLevel::info,
      fmt::format("{} -> {}{}{}", to_string(state_), to_string(to), why.empty() ? "" : ": ", why));
  state_ = to;
}

const std::string& UnitRuntime::current_target() const { return config_.targets[target_].id; }

hal::Status UnitRuntime::configure() {
  if (state_ != State::unconfigured)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("unit {}: configure() in state {}", config_.unit, to_string(state_)));
  SWARMLOC_TRY(config_.validate());
  if (!devices_.servo || !devices_.lidar || !devices_.camera)
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("unit {}: servo, lidar and camera are all needed", config_.unit));

  encoder_period_ = period_of(config_.encoder_rate_hz);
  lidar_period_ = period_of(config_.lidar_rate_hz);
  detector_period_ = period_of(config_.detector_rate_hz);
  control::BufferConfig enc;
  enc.period = control::kStepsPerRev;  // steps live on the circle
  enc.max_gap = 3 * encoder_period_ + 5ms;
  control::BufferConfig lid;
  lid.max_gap = lidar_period_ * 5 / 2;  // one missed reading is interpolated over, two are a dropout
  auto e = control::MeasurementBuffer::create(enc);
  if (!e) return std::move(e).error();
  encoder_ = std::move(e).value();
  auto l = control::MeasurementBuffer::create(lid);
  if (!l) return std::move(l).error();
  lidar_ = std::move(l).value();

  detectors_.clear();
  for (std::size_t i = 0; i < config_.targets.size(); ++i) {
    vision::ParticleDetectorConfig dc = config_.detector;
    dc.colours = config_.targets[i].colours;
    dc.seed = config_.detector.seed + 7919 * i;
    auto d = vision::ParticleDetector::create(dc);
    if (!d) return hal::make_error(ErrorKind::invalid_argument,
                                   fmt::format("unit {}: detector for target {}: {}", config_.unit, config_.targets[i].id, d.error().message));
    detectors_.push_back(std::make_unique<vision::ParticleDetector>(std::move(d).value()));
  }

  if (auto p = devices_.servo->probe(); !p)
    return hal::make_error(p.error().kind, fmt::format("unit {}: servo: {}", config_.unit, p.error().describe()));
  if (auto s = devices_.lidar->initialize(); !s)
    return hal::make_error(s.error().kind, fmt::format("unit {}: lidar: {}", config_.unit, s.error().describe()));

  SWARMLOC_TRY(transport_.subscribe(transport::MessageKind::schedule, config_.unit, [this](const transport::Message& m) {
    const auto& s = std::get<transport::Schedule>(m);
    slots_ = s.slots;
    apply_assignment(slots_);
    // A visit still searching blind gets the hint that arrived meanwhile (once per visit).
    if (!visit_hinted_ && phase_ == TargetPhase::search && state_ == State::active) arm_search_hint();
  }));
  SWARMLOC_TRY(transport_.subscribe(transport::MessageKind::pose, config_.unit, [this](const transport::Message& m) {
    pose_ = std::get<transport::PoseEstimate>(m);
  }));
  // A new epoch per run: the base tells a restarted unit's seq 0 from a duplicate. Wall-clock
  // microseconds order the runs of a process across restarts; within one process two runtimes
  // configured in the same microsecond (a harness restarting a unit) still get distinct,
  // increasing epochs.
  static std::atomic<std::uint64_t> last_epoch{0};
  const std::uint64_t now_us = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  std::uint64_t prev = last_epoch.load(), next = 0;
  do {
    next = std::max(now_us, prev + 1);
  } while (!last_epoch.compare_exchange_weak(prev, next));
  epoch_ = next;
  seq_ = 0;
  if (config_.time.source == "system") {
    time_ = std::make_unique<timesync::SystemTimeSource>(config_.time, clock_, hal::RealtimeClock::instance(), kernel_clock);
  } else {
    auto in_band = std::make_unique<timesync::InBandTimeSync>(
        config_.time, config_.unit, epoch_, transport_, clock_, [this](const std::string& line) { log(LogLevel::warn, line); });
    SWARMLOC_TRY(in_band->subscribe());
    time_ = std::move(in_band);
  }
  sync_state_ = timesync::SyncState::waiting;
  next_reminder_ = clock_.now();
  head_ = std::make_unique<Xl430HeadServo>(*devices_.servo);
  controller_ = std::make_unique<control::ServoController>(*head_, encoder_, config_.controller);
  transition(State::inactive, fmt::format("{} targets, lidar {}, servo id {}", config_.targets.size(),
                                          devices_.lidar->address(), config_.servo_id));
  return {};
}

hal::Status UnitRuntime::do_activate() {
  auto& s = *devices_.servo;
  SWARMLOC_TRY(s.set_torque(false));
  SWARMLOC_TRY(s.set_operating_mode(dxl::OperatingMode::position));
  SWARMLOC_TRY(s.set_profile(config_.servo_profile_velocity, 0));
  SWARMLOC_TRY(s.set_torque(true));
  devices_.camera->stop();
  hal::VideoConfig vc;
  vc.width = config_.camera_width;
  vc.height = config_.camera_height;
  SWARMLOC_TRY(devices_.camera->start(vc));
  const auto now = clock_.now();
  next_encoder_ = next_lidar_ = now;
  next_frame_ = now + encoder_period_;  // one encoder reading first: the controller needs it
  return {};
}

hal::Status UnitRuntime::activate() {
  if (state_ != State::inactive)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("unit {}: activate() in state {}", config_.unit, to_string(state_)));
  if (auto s = do_activate(); !s) {
    transition(State::error, s.error().describe());
    return s;
  }
  restart_cycle(0);
  transition(State::active, fmt::format("tracking {}", current_target()));
  return {};
}

void UnitRuntime::stop() {
  if (state_ == State::finished || state_ == State::unconfigured) return;
  if (state_ == State::active || state_ == State::error) {
    (void)devices_.servo->set_torque(false);
    devices_.camera->stop();
  }
  transition(State::finished, fmt::format("{} measurements published", stats_.measurements));
}

void UnitRuntime::device_error(const hal::Error& e, std::string_view what) {
  ++stats_.device_errors;
  transition(State::error, fmt::format("{}: {}", what, e.describe()));
  next_recovery_ = clock_.now();
}

bool UnitRuntime::synced(hal::TimePoint t) const { return time_ && time_->state(t) == timesync::SyncState::synced; }

transport::SyncReport UnitRuntime::sync_report() const {
  return time_ ? time_->report(clock_.now()) : transport::SyncReport{};
}

timesync::SyncState UnitRuntime::sync_state() const {
  return time_ ? time_->state(clock_.now()) : timesync::SyncState::waiting;
}

std::optional<double> UnitRuntime::swarm_seconds(hal::TimePoint t) const {
  if (!synced(clock_.now())) return std::nullopt;
  return time_->to_swarm(t);
}

void UnitRuntime::watch_sync(hal::TimePoint now) {
  const auto state = time_->state(now);
  const bool changed = state != sync_state_;
  if (changed || (state != timesync::SyncState::synced && now >= next_reminder_)) {
    log(state == timesync::SyncState::synced ? LogLevel::info : LogLevel::warn, time_->describe(now));
    next_reminder_ = now + kWaitingReminder;
  }
  if (changed && state == timesync::SyncState::synced) synced_since_ = now;
  sync_state_ = state;
  // Synced, the schedule required, and no slot has ever come: say why the LiDAR stays dark.
  if (state == timesync::SyncState::synced && config_.require_schedule && slots_.empty() &&
      now - synced_since_ >= kNoScheduleGrace && now >= next_schedule_reminder_) {
    log(LogLevel::warn, fmt::format("LiDAR held: no schedule from the base for swarm '{}' yet (lidar.require_schedule: "
                                    "the LiDAR fires only inside the base's slots)",
                                    config_.swarm));
    next_schedule_reminder_ = now + kWaitingReminder;
  }
}

bool UnitRuntime::lidar_allowed(hal::TimePoint t) const {
  if (!config_.require_schedule) return true;
  // Slots are in swarm time: without it no slot can be told open (swarm_time.hpp).
  const auto swarm = swarm_seconds(t);
  if (!swarm) return false;
  const double s = *swarm;
  const std::string& target = config_.targets[target_].id;
  return std::any_of(slots_.begin(), slots_.end(), [&](const transport::ScheduleSlot& slot) {
    return slot.start <= s && s < slot.end && (slot.target.empty() || slot.target == target);
  });
}

void UnitRuntime::set_phase(TargetPhase p) {
  if (p == phase_) return;
  log(LogLevel::debug, fmt::format("{}: {} -> {}", current_target(), to_string(phase_), to_string(p)));
  phase_ = p;
}

std::vector<std::string> UnitRuntime::active_targets() const {
  std::vector<std::string> ids;
  for (std::size_t i : active_) ids.push_back(config_.targets[i].id);
  return ids;
}

void UnitRuntime::apply_assignment(const std::vector<transport::ScheduleSlot>& slots) {
  std::vector<std::size_t> wanted;
  bool unknown = false;
  for (const auto& slot : slots) {
    if (slot.target.empty()) continue;
    std::size_t i = 0;
    while (i < config_.targets.size() && config_.targets[i].id != slot.target) ++i;
    if (i == config_.targets.size()) {
      unknown = true;  // no colour model for it: this unit cannot find it
      continue;
    }
    if (std::find(wanted.begin(), wanted.end(), i) == wanted.end()) wanted.push_back(i);
  }
  if (unknown) ++stats_.unknown_assigned;
  if (wanted.empty()) {  // no named target (or none it knows): its own cycle over every target
    for (std::size_t i = 0; i < config_.targets.size(); ++i) wanted.push_back(i);
  }
  // The same targets re-ranked (the base orders them by worth, which shifts from one
  // assignment to the next) change nothing: the cycle keeps its order.
  auto sorted = [](std::vector<std::size_t> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  if (sorted(wanted) == sorted(active_)) return;
  active_ = std::move(wanted);
  ++stats_.retargets;
  log(LogLevel::info, fmt::format("targets: {}", fmt::join(active_targets(), ", ")));
  if (auto it = std::find(active_.begin(), active_.end(), target_); it != active_.end()) {
    cycle_pos_ = static_cast<std::size_t>(it - active_.begin());  // the current visit goes on
    return;
  }
  if (state_ == State::unconfigured) return;
  cycle_pos_ = 0;
  restart_cycle(active_.front());
  detectors_[target_]->reset();
}

void UnitRuntime::restart_cycle(std::size_t index) {
  if (active_.empty())
    for (std::size_t i = 0; i < config_.targets.size(); ++i) active_.push_back(i);
  index %= config_.targets.size();
  auto it = std::find(active_.begin(), active_.end(), index);
  if (it == active_.end()) it = active_.begin();
  cycle_pos_ = static_cast<std::size_t>(it - active_.begin());
  target_ = *it;
  readings_ = 0;
  locked_ = 0;
  pending_.clear();
  phase_ = TargetPhase::search;
  target_started_ = clock_.now();
  visit_hinted_ = false;
  if (controller_) arm_search_hint();
}

void UnitRuntime::arm_search_hint() {
  const std::string& id = config_.targets[target_].id;
  auto slot = std::find_if(slots_.begin(), slots_.end(),
                           [&](const transport::ScheduleSlot& s) { return s.target == id && s.hint; });
  if (slot == slots_.end()) {
    controller_->set_search_hint(std::nullopt);
    return;
  }
  // The inverse of the measurement's θ = (enc − zero_step)·kRadPerStep + pixel bearing
  // (resolve_pending): with the target on p_c the head stands at zero_step + θ/kRadPerStep.
  control::SearchHint h;
  h.goal_steps = config_.zero_step + slot->hint->bearing / dxl::kRadPerStep;
  h.sigma_rad = slot->hint->sigma;
  controller_->set_search_hint(h);
  visit_hinted_ = true;
}

void UnitRuntime::next_target(bool completed) {
  if (completed) {
    ++stats_.targets_completed;
  } else {
    ++stats_.targets_timed_out;
    if (readings_ == 0)
      log(LogLevel::info, fmt::format("{}: not found within {} s, next target", current_target(), config_.target_timeout_s));
    else
      log(LogLevel::info, fmt::format("{}: {} of {} readings within {} s, next target", current_target(), readings_,
                                      config_.readings_per_target, config_.target_timeout_s));
  }
  const std::size_t before = target_;
  restart_cycle(active_[(cycle_pos_ + 1) % active_.size()]);
  if (target_ != before) detectors_[target_]->reset();
}

hal::Status UnitRuntime::sample_encoder(hal::TimePoint) {
  auto pos = head_->present_position_steps();
  hal::Status s;
  if (pos) {
    const auto t = clock_.now();
    // Two reads within one clock tick (a simulated bus) carry no new information.
    if (encoder_.empty() || t > encoder_.newest().t) s = encoder_.push(t, static_cast<double>(*pos));
  } else {
    s = std::move(pos).error();
  }
  if (s && devices_.servo->alert()) {
    // The status packet's alert bit: Hardware Error Status is non-zero. An overload or
    // overheating shutdown turns the torque off, so the head no longer follows its goal; the
    // encoder still reads true, but nothing tracks. Only a REBOOT clears it (e-manual
    // "Shutdown"); the recovery path does that and re-applies the configuration.
    ++stats_.servo_hardware_errors;
    servo_reboot_needed_ = true;
    auto hw = devices_.servo->hardware_error();
    return hal::make_error(ErrorKind::protocol,
                           fmt::format("hardware error status: {}", hw ? hw->describe() : "unreadable: " + hw.error().describe()));
  }
  if (!s) {
    // One lost status packet is the bus's business (it retried already); a run of them is
    // a servo that went away.
    if (++encoder_failures_ >= kEncoderFailuresForError) {
      encoder_failures_ = 0;
      return s;
    }
    return {};
  }
  encoder_failures_ = 0;
  ++stats_.encoder_samples;
  return {};
}

hal::Status UnitRuntime::sample_lidar(hal::TimePoint now) {
  if (phase_ == TargetPhase::search) return {};  // nothing to range: do not light up the room
  if (!lidar_allowed(now)) {
    ++(synced(now) ? stats_.lidar_not_scheduled : stats_.lidar_unsynced);  // only a required schedule says no
    return {};
  }
  auto m = devices_.lidar->measure();
  if (!m) {
    // The driver counts consecutive failures and power-cycles the LiDAR itself; a failed
    // reading only leaves a gap in the buffer, which no image time interpolates across.
    ++stats_.lidar_invalid;
    log(LogLevel::debug, fmt::format("lidar: {}", m.error().describe()));
    return {};
  }
  ++stats_.lidar_readings;
  if (!lidar_.empty() && m->time <= lidar_.newest().t) return {};
  // Readings taken while the head turns hit the background beside the landmark (§5.1.2).
  // The reading completes after the newest encoder sample: judge the head's motion up to it.
  const hal::TimePoint judged = encoder_.empty() ? m->time : std::min(m->time, encoder_.newest().t);
  const bool valid = m->valid && m->distance_cm > 1 && slew_gate_.head_still(encoder_, judged);
  if (!valid) ++stats_.lidar_invalid;
  return lidar_.push(m->time, static_cast<double>(m->distance_cm), valid);
}

hal::Status UnitRuntime::process_frame(hal::TimePoint now) {
  auto frame = devices_.camera->next_frame(now + 2 * detector_period_);
  if (!frame && frame.error().kind == ErrorKind::timeout) {
    // A late frame, or a camera gone silent: the session below counts them and reopens the
    // device when there are enough in a row (its error message then says so).
    ++stats_.frame_timeouts;
    ++timeouts_in_a_row_;
    const auto reopens = devices_.camera->stats().timeout_reopens;
    if (reopens > stats_.camera_reopens) {
      stats_.camera_reopens = reopens;
      log(LogLevel::warn, fmt::format("camera: {}", frame.error().describe()));
    } else {
      log(LogLevel::debug, fmt::format("camera: {} ({} in a row)", frame.error().describe(), timeouts_in_a_row_));
    }
    return {};
  }
  if (!frame) return std::move(frame).error();
  if (timeouts_in_a_row_ >= 2)
    log(LogLevel::info, fmt::format("camera: frames again after {} timeouts in a row", timeouts_in_a_row_));
  timeouts_in_a_row_ = 0;
  // A source hands each frame out once; this guards one that does not. Sequence numbers
  // start again at 0 after a stream restart or reopen, so the stamp decides too.
  if (have_frame_ && frame->sequence == last_frame_sequence_ && frame->timestamp == last_frame_stamp_) return {};
  have_frame_ = true;
  last_frame_sequence_ = frame->sequence;
  last_frame_stamp_ = frame->timestamp;
  ++stats_.frames;
  auto image = vision::view_of(*frame);
  if (!image) return std::move(image).error();
  // The measurement belongs to the middle of the exposure (§3.3.1). uvcvideo stamps the first
  // USB payload, not the start of exposure its flag claims: only a calibrated offset
  // (camera.latency_ms) finds the middle; without one the flag is believed.
  const auto ms = [](double v) { return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double, std::milli>(v)); };
  const hal::TimePoint t_image =
      camera::image_time(*frame, ms(config_.exposure_ms),
                         config_.camera_latency_ms ? std::optional<hal::Duration>(ms(*config_.camera_latency_ms)) : std::nullopt);
  // The controller and the measurement read the encoder AT the image time: make sure a
  // sample after it exists (the 100 Hz task may be up to one period behind the frame).
  if (encoder_.empty() || encoder_.newest().t < t_image) {
    if (auto s = sample_encoder(now); !s) return s;
  }
  auto& detector = *detectors_[target_];
  auto det = detector.detect(*image, t_image);
  if (!det) return std::move(det).error();
  // Until the target is locked, iterate on the same image (the thesis's detector keeps
  // iterating on the last image while no new one has arrived).
  for (int k = 1; k < config_.acquire_iterations && phase_ != TargetPhase::measure; ++k) {
    det = detector.detect(*image, t_image);
    if (!det) return std::move(det).error();
  }
  if (det->detected) ++stats_.detections;
  auto ctl = controller_->update(*det, now);
  const auto& searched = controller_->search_stats();
  stats_.searches = searched.searches;
  stats_.hinted_searches = searched.hinted;
  stats_.hint_first_stop_hits = searched.found_at_hint;
  stats_.hint_fallbacks = searched.hint_exhausted;
  if (!ctl) {
    log(LogLevel::debug, fmt::format("controller: {}", ctl.error().describe()));
    return {};
  }
  if (!det->detected || ctl->mode != control::ControlMode::track) {
    locked_ = 0;
    if (ctl->mode == control::ControlMode::search) set_phase(TargetPhase::search);
  } else {
    const bool centred = std::abs(ctl->error_rad) < config_.lock_error_rad;
    locked_ = centred ? locked_ + 1 : 0;
    if (locked_ >= config_.lock_frames) {
      set_phase(TargetPhase::measure);
      pending_.push_back({t_image, ctl->error_rad, target_});
    } else if (phase_ != TargetPhase::measure || !centred) {
      set_phase(TargetPhase::acquire);
    }
  }
  if (now - target_started_ > std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(config_.target_timeout_s)))
    next_target(false);
  return {};
}

void UnitRuntime::resolve_pending(hal::TimePoint now) {
  while (!pending_.empty()) {
    const PendingImage p = pending_.front();
    if (p.target != target_) {
      pending_.pop_front();
      continue;
    }
    const control::Lookup enc = encoder_.at(p.t);
    const control::Lookup lid = lidar_.at(p.t);
    const bool waiting = (!enc && enc.reason() == control::NoData::future) ||
                         (!lid && (lid.reason() == control::NoData::future || lid.reason() == control::NoData::empty));
    if (waiting && now - p.t < kPendingLimit) return;  // the sample after the image is yet to come
    pending_.pop_front();
    if (!enc || !lid) {
      ++stats_.measurements_dropped;
      continue;
    }
    // Never published with a time that is not swarm time: a reading taken before the unit
    // could tell it is dropped and counted.
    const auto t_swarm = swarm_seconds(p.t);
    if (!t_swarm || *t_swarm < 0) {
      ++stats_.measurements_unsynced;
      continue;
    }
    const auto& target = config_.targets[p.target];
    const auto& model = config_.lidar_model_or_default();
    const double d_mm = model.to_mm(lid.value());                 // f⁻¹ (§3.4.2.1)
    transport::Measurement m;
    m.header.unit = config_.unit;
    m.header.epoch = epoch_;
    m.header.seq = seq_;
    m.header.t = *t_swarm;
    m.target = target.id;
    m.rho = d_mm + target.radius_mm;                              // ρ = d + R (docs/estimation.md)
    m.theta = dxl::wrap_angle((enc.value() - config_.zero_step) * dxl::kRadPerStep + p.bearing_rad);
    m.sigma_rho = model.sigma_mm(d_mm);                           // σ_dM / k
    m.sigma_theta = config_.angle_sigma_rad.at(d_mm);
    if (auto s = transport_.publish(m); !s) {
      ++stats_.publish_failures;
      log(LogLevel::warn, fmt::format("publish: {}", s.error().describe()));
      continue;
    }
    ++seq_;
    ++stats_.measurements;
    last_measurement_ = m;
    if (listener_) listener_(m);
    if (++readings_ >= config_.readings_per_target) {
      next_target(true);
      return;
    }
  }
}

hal::Result<hal::TimePoint> UnitRuntime::step() {
  const auto now = clock_.now();
  switch (state_) {
    case State::unconfigured:
    case State::finished:
      return hal::make_error(ErrorKind::invalid_argument,
                             fmt::format("unit {}: step() in state {}", config_.unit, to_string(state_)));
    case State::inactive:
      transport_.poll(std::chrono::milliseconds(0));
      return std::min(now + 100ms, sync_step(now));
    case State::error:
      transport_.poll(std::chrono::milliseconds(0));
      (void)sync_step(now);
      if (now >= next_recovery_) {
        hal::Status s;
        if (servo_reboot_needed_) {
          s = devices_.servo->clear_hardware_error(clock_);
          if (s) {
            ++stats_.servo_reboots;
            servo_reboot_needed_ = false;
            log(LogLevel::info, "servo rebooted: hardware error cleared");
          }
        }
        if (s) s = do_activate();  // the reboot reset RAM: mode, profile, torque again
        if (s) {
          ++stats_.recoveries;
          encoder_.clear();
          lidar_.clear();
          restart_cycle(target_);
          transition(State::active, "recovered");
          return clock_.now();
        } else {
          log(LogLevel::warn, fmt::format("recovery failed: {}", s.error().describe()));
          next_recovery_ = now + 1s;
        }
      }
      return next_recovery_;
    case State::active: break;
  }
  transport_.poll(std::chrono::milliseconds(0));
  const hal::TimePoint next_sync = sync_step(now);
  auto advance = [&](hal::TimePoint& next, hal::Duration period) {
    next += period;
    if (next <= now) next = now + period;  // fell behind: skip, do not burst
  };
  if (now >= next_encoder_) {
    advance(next_encoder_, encoder_period_);
    if (auto s = sample_encoder(now); !s) {
      device_error(s.error(), "servo");
      return next_recovery_;
    }
  }
  if (now >= next_lidar_) {
    advance(next_lidar_, lidar_period_);
    if (auto s = sample_lidar(clock_.now()); !s) log(LogLevel::debug, fmt::format("lidar buffer: {}", s.error().describe()));
  }
  if (now >= next_frame_) {
    advance(next_frame_, detector_period_);
    if (auto s = process_frame(clock_.now()); !s) {
      device_error(s.error(), servo_reboot_needed_ ? "servo" : "camera");  // the frame task reads the encoder too
      return next_recovery_;
    }
  }
  resolve_pending(clock_.now());
  return std::min({next_encoder_, next_lidar_, next_frame_, next_sync});
}

hal::TimePoint UnitRuntime::sync_step(hal::TimePoint now) {
  const hal::TimePoint next = time_->step(now);
  watch_sync(now);
  return next;
}

hal::Status UnitRuntime::run_until(hal::TimePoint until) {
  while (state_ != State::finished && clock_.now() < until) {
    auto next = step();
    if (!next) return std::move(next).error();
    clock_.sleep_until(std::min(*next, until));
  }
  return {};
}

}  // namespace swarmloc::runtime
