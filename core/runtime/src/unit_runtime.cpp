#include "swarmloc/runtime/unit_runtime.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "swarmloc/camera/camera.hpp"
#include "swarmloc/dynamixel/angle.hpp"
#include "swarmloc/hal/linux/kernel_clock.hpp"

namespace swarmloc::runtime {

namespace {

using namespace std::chrono_literals;
using hal::ErrorKind;

// A pending image waits at most this long for the LiDAR sample after it (two 20 Hz periods
// plus the acquisition time); older ones are dropped as "no data".
constexpr hal::Duration kPendingLimit = 300ms;
// While the unit cannot measure for want of time sync or a schedule, it says why this often.
constexpr hal::Duration kWaitingReminder = 30s;
// Synced but no schedule slot for this long: the LiDAR is held and the log says so.
constexpr hal::Duration kNoScheduleGrace = 5s;

hal::Result<timesync::KernelClock> kernel_clock() {
  SWARMLOC_TRY_ASSIGN(const auto s, hal::sys::read_kernel_clock_status());
  return timesync::KernelClock{s.synchronized, s.max_error_s, s.est_error_s, s.freq_ppm};
}

std::vector<std::string> target_ids(const UnitConfig& c) {
  std::vector<std::string> ids;
  for (const auto& t : c.targets) ids.push_back(t.id);
  return ids;
}

VisitRules visit_rules(const UnitConfig& c) {
  return VisitRules{c.lock_frames, c.readings_per_target, c.target_timeout_s};
}

hal::Duration ms(double v) {
  return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double, std::milli>(v));
}

}  // namespace

std::string_view to_string(State s) noexcept {
  switch (s) {
    case State::unconfigured:
      return "unconfigured";
    case State::inactive:
      return "inactive";
    case State::active:
      return "active";
    case State::error:
      return "error";
    case State::finished:
      return "finished";
  }
  return "?";
}

UnitRuntime::UnitRuntime(UnitConfig config, UnitDevices devices, transport::Transport& transport,
                         hal::Clock& clock, LogSink log, transport::EpochSource epochs)
    : config_(std::move(config)),
      devices_(devices),
      transport_(transport),
      clock_(clock),
      log_(log ? std::move(log) : null_sink()),
      epochs_(epochs ? std::move(epochs) : transport::wall_clock_epochs()),
      cycle_(target_ids(config_), visit_rules(config_)) {}

UnitRuntime::~UnitRuntime() {
  stop();
}

void UnitRuntime::log(LogLevel level, const std::string& line) const {
  log_(level, config_.unit, line);
}

void UnitRuntime::transition(State to, std::string_view why) {
  log(to == State::error ? LogLevel::warn : LogLevel::info,
      fmt::format("{} -> {}{}{}", to_string(state_), to_string(to), why.empty() ? "" : ": ", why));
  state_ = to;
}

const std::string& UnitRuntime::current_target() const {
  return cycle_.target_id();
}

hal::Status UnitRuntime::configure() {
  if (state_ != State::unconfigured)
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("unit {}: configure() in state {}", config_.unit, to_string(state_)));
  SWARMLOC_TRY(config_.validate());
  if (!devices_.servo || !devices_.lidar || !devices_.camera)
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("unit {}: servo, lidar and camera are all needed", config_.unit));
  SWARMLOC_TRY(make_buffers());
  SWARMLOC_TRY(make_detectors());
  SWARMLOC_TRY(devices_.servo->probe().with_context(fmt::format("unit {}: servo", config_.unit)));
  SWARMLOC_TRY(
      devices_.lidar->initialize().with_context(fmt::format("unit {}: lidar", config_.unit)));
  SWARMLOC_TRY(subscribe());
  // A new epoch per run: the base tells a restarted unit's seq 0 from a duplicate.
  epoch_ = epochs_();
  seq_ = 0;
  SWARMLOC_TRY(start_time_source());
  head_ = std::make_unique<Xl430HeadServo>(*devices_.servo);
  controller_ = std::make_unique<control::ServoController>(*head_, encoder_, config_.controller);
  transition(State::inactive,
             fmt::format("{} targets, lidar {}, servo id {}", config_.targets.size(),
                         devices_.lidar->address(), config_.servo_id));
  return {};
}

hal::Status UnitRuntime::make_buffers() {
  encoder_task_ = PeriodicTask(period_of(config_.encoder_rate_hz));
  lidar_task_ = PeriodicTask(period_of(config_.lidar_rate_hz));
  frame_task_ = PeriodicTask(period_of(config_.detector_rate_hz));
  sensing::BufferConfig enc;
  enc.period = control::kStepsPerRev;  // steps live on the circle
  enc.max_gap = 3 * encoder_task_.period() + 5ms;
  sensing::BufferConfig lid;
  // One missed reading is interpolated over, two are a dropout.
  lid.max_gap = lidar_task_.period() * 5 / 2;
  SWARMLOC_TRY_ASSIGN(encoder_, sensing::MeasurementBuffer::create(enc));
  SWARMLOC_TRY_ASSIGN(lidar_, sensing::MeasurementBuffer::create(lid));
  return {};
}

hal::Status UnitRuntime::make_detectors() {
  detectors_.clear();
  for (std::size_t i = 0; i < config_.targets.size(); ++i) {
    vision::ParticleDetectorConfig dc = config_.detector;
    dc.colours = config_.targets[i].colours;
    dc.seed = config_.detector.seed + 7919 * i;
    SWARMLOC_TRY_ASSIGN(
        auto d, vision::ParticleDetector::create(dc).with_context(fmt::format(
                    "unit {}: detector for target {}", config_.unit, config_.targets[i].id)));
    detectors_.push_back(std::make_unique<vision::ParticleDetector>(std::move(d)));
    detectors_.back()->set_pool(detector_pool_);
  }
  return {};
}

void UnitRuntime::set_detector_pool(parallel::Pool* pool) {
  detector_pool_ = pool;
  for (auto& d : detectors_) d->set_pool(pool);
}

hal::Status UnitRuntime::subscribe() {
  using transport::MessageKind;
  SWARMLOC_TRY(transport_.subscribe(
      MessageKind::schedule, config_.unit, [this](const transport::Message& m) {
        slots_ = std::get<transport::Schedule>(m).slots;
        apply_assignment(slots_);
        // A visit still searching blind gets the hint that arrived meanwhile (once per visit).
        if (!cycle_.hinted() && cycle_.phase() == TargetPhase::search && state_ == State::active)
          arm_search_hint();
      }));
  return transport_.subscribe(MessageKind::pose, config_.unit, [this](const transport::Message& m) {
    pose_ = std::get<transport::PoseEstimate>(m);
  });
}

hal::Status UnitRuntime::start_time_source() {
  if (config_.time.source == timesync::TimeSource::system) {
    time_ = std::make_unique<timesync::SystemTimeSource>(
        config_.time, clock_, hal::RealtimeClock::instance(), kernel_clock);
  } else {
    auto in_band = std::make_unique<timesync::InBandTimeSync>(
        config_.time, config_.unit, epoch_, transport_, clock_,
        [this](const std::string& line) { log(LogLevel::warn, line); });
    SWARMLOC_TRY(in_band->subscribe());
    time_ = std::move(in_band);
  }
  sync_.state = timesync::SyncState::waiting;
  sync_.next_reminder = clock_.now();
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
  encoder_task_.start_at(now);
  lidar_task_.start_at(now);
  frame_task_.start_at(
      now + encoder_task_.period());  // one encoder reading first: the controller needs it
  return {};
}

hal::Status UnitRuntime::activate() {
  if (state_ != State::inactive)
    return hal::make_error(
        ErrorKind::invalid_argument,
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
  recovery_.failed(clock_.now());
}

hal::TimePoint UnitRuntime::recover(hal::TimePoint now) {
  const auto r = recovery_.attempt(
      now, [&] { return devices_.servo->clear_hardware_error(clock_); },
      [&] { return do_activate(); });
  if (r.rebooted) {
    ++stats_.servo_reboots;
    log(LogLevel::info, "servo rebooted: hardware error cleared");
  }
  if (!r.attempted) return recovery_.next_attempt();
  if (!r.status) {
    log(LogLevel::warn, fmt::format("recovery failed: {}", r.status.error().describe()));
    return recovery_.next_attempt();
  }
  ++stats_.recoveries;
  encoder_.clear();
  lidar_.clear();
  restart_cycle(cycle_.target());
  transition(State::active, "recovered");
  return clock_.now();
}

bool UnitRuntime::synced(hal::TimePoint t) const {
  return time_ && time_->state(t) == timesync::SyncState::synced;
}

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
  const bool changed = state != sync_.state;
  if (changed || (state != timesync::SyncState::synced && now >= sync_.next_reminder)) {
    log(state == timesync::SyncState::synced ? LogLevel::info : LogLevel::warn,
        time_->describe(now));
    sync_.next_reminder = now + kWaitingReminder;
  }
  if (changed && state == timesync::SyncState::synced) sync_.synced_since = now;
  sync_.state = state;
  // Synced, the schedule required, and no slot has ever come: say why the LiDAR stays dark.
  if (state == timesync::SyncState::synced && config_.require_schedule && slots_.empty() &&
      now - sync_.synced_since >= kNoScheduleGrace && now >= sync_.next_schedule_reminder) {
    log(LogLevel::warn,
        fmt::format(
            "LiDAR held: no schedule from the base for swarm '{}' yet (lidar.require_schedule: "
            "the LiDAR fires only inside the base's slots)",
            config_.swarm));
    sync_.next_schedule_reminder = now + kWaitingReminder;
  }
}

bool UnitRuntime::lidar_allowed(hal::TimePoint t) const {
  if (!config_.require_schedule) return true;
  // Slots are in swarm time: without it no slot can be told open (swarm_time.hpp).
  const auto swarm = swarm_seconds(t);
  if (!swarm) return false;
  const double s = *swarm;
  const std::string& target = cycle_.target_id();
  return std::any_of(slots_.begin(), slots_.end(), [&](const transport::ScheduleSlot& slot) {
    return slot.start <= s && s < slot.end && (slot.target.empty() || slot.target == target);
  });
}

std::vector<std::string> UnitRuntime::active_targets() const {
  return cycle_.active_ids();
}

void UnitRuntime::apply_assignment(const std::vector<transport::ScheduleSlot>& slots) {
  const auto a = cycle_.assign(slots);
  if (a.unknown) ++stats_.unknown_assigned;
  if (!a.changed) return;
  ++stats_.retargets;
  log(LogLevel::info, fmt::format("targets: {}", fmt::join(active_targets(), ", ")));
  if (!a.visit_ended || state_ == State::unconfigured) return;
  restart_cycle(cycle_.active().front());
  detectors_[cycle_.target()]->reset();
}

void UnitRuntime::restart_cycle(std::size_t index) {
  cycle_.restart(index, clock_.now());
  pending_.clear();
  if (controller_) arm_search_hint();
}

void UnitRuntime::arm_search_hint() {
  const std::string& id = cycle_.target_id();
  auto slot = std::find_if(slots_.begin(), slots_.end(), [&](const transport::ScheduleSlot& s) {
    return s.target == id && s.hint;
  });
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
  cycle_.mark_hinted();
}

void UnitRuntime::next_target(bool completed) {
  if (completed) {
    ++stats_.targets_completed;
  } else {
    ++stats_.targets_timed_out;
    if (cycle_.readings() == 0)
      log(LogLevel::info, fmt::format("{}: not found within {} s, next target", current_target(),
                                      config_.target_timeout_s));
    else
      log(LogLevel::info,
          fmt::format("{}: {} of {} readings within {} s, next target", current_target(),
                      cycle_.readings(), config_.readings_per_target, config_.target_timeout_s));
  }
  const std::size_t before = cycle_.target();
  restart_cycle(cycle_.next_in_cycle());
  if (cycle_.target() != before) detectors_[cycle_.target()]->reset();
}

hal::Status UnitRuntime::sample_encoder(hal::TimePoint) {
  auto pos = head_->present_position_steps();
  hal::Status s;
  if (pos) {
    const auto t = clock_.now();
    // Two reads within one clock tick (a simulated bus) carry no new information.
    if (encoder_.empty() || t > encoder_.newest().t)
      s = encoder_.push(t, static_cast<double>(*pos));
  } else {
    s = std::move(pos).error();
  }
  if (s && devices_.servo->alert()) {
    // The status packet's alert bit: Hardware Error Status is non-zero. An overload or
    // overheating shutdown turns the torque off, so the head no longer follows its goal; the
    // encoder still reads true, but nothing tracks (recovery.hpp: only a REBOOT clears it).
    ++stats_.servo_hardware_errors;
    recovery_.servo_alert();
    auto hw = devices_.servo->hardware_error();
    return hal::make_error(
        ErrorKind::protocol,
        fmt::format("hardware error status: {}",
                    hw ? hw->describe() : "unreadable: " + hw.error().describe()));
  }
  if (!s) return recovery_.encoder_failed() ? s : hal::Status{};
  recovery_.encoder_ok();
  ++stats_.encoder_samples;
  return {};
}

hal::Status UnitRuntime::sample_lidar(hal::TimePoint now) {
  if (cycle_.phase() == TargetPhase::search)
    return {};  // nothing to range: do not light up the room
  if (!lidar_allowed(now)) {
    ++(synced(now) ? stats_.lidar_not_scheduled
                   : stats_.lidar_unsynced);  // only a required schedule says no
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

hal::Result<std::optional<hal::FrameView>> UnitRuntime::take_frame(hal::TimePoint now) {
  auto frame = devices_.camera->next_frame(now + 2 * frame_task_.period());
  if (!frame && frame.error().kind == ErrorKind::timeout) {
    // A late frame, or a camera gone silent: the session below counts them and reopens the
    // device when there are enough in a row (its error message then says so).
    ++stats_.frame_timeouts;
    ++frames_.timeouts_in_a_row;
    const auto reopens = devices_.camera->stats().timeout_reopens;
    if (reopens > stats_.camera_reopens) {
      stats_.camera_reopens = reopens;
      log(LogLevel::warn, fmt::format("camera: {}", frame.error().describe()));
    } else {
      log(LogLevel::debug, fmt::format("camera: {} ({} in a row)", frame.error().describe(),
                                       frames_.timeouts_in_a_row));
    }
    return std::optional<hal::FrameView>{};
  }
  if (!frame) return std::move(frame).error();
  if (frames_.timeouts_in_a_row >= 2)
    log(LogLevel::info,
        fmt::format("camera: frames again after {} timeouts in a row", frames_.timeouts_in_a_row));
  frames_.timeouts_in_a_row = 0;
  // A source hands each frame out once; this guards one that does not. Sequence numbers
  // start again at 0 after a stream restart or reopen, so the stamp decides too.
  if (frames_.any && frame->sequence == frames_.sequence && frame->timestamp == frames_.stamp)
    return std::optional<hal::FrameView>{};
  frames_.any = true;
  frames_.sequence = frame->sequence;
  frames_.stamp = frame->timestamp;
  return std::optional<hal::FrameView>{*frame};
}

hal::Status UnitRuntime::process_frame(hal::TimePoint now) {
  SWARMLOC_TRY_ASSIGN(const auto frame, take_frame(now));
  if (!frame) return {};
  ++stats_.frames;
  SWARMLOC_TRY_ASSIGN(const auto image, vision::view_of(*frame));
  // The measurement belongs to the middle of the exposure (§3.3.1). uvcvideo stamps the first
  // USB payload, not the start of exposure its flag claims: only a calibrated offset
  // (camera.latency_ms) finds the middle; without one the flag is believed.
  const auto latency = config_.camera_latency_ms
                           ? std::optional<hal::Duration>(ms(*config_.camera_latency_ms))
                           : std::nullopt;
  const hal::TimePoint t_image = camera::image_time(*frame, ms(config_.exposure_ms), latency);
  // The controller and the measurement read the encoder AT the image time: make sure a
  // sample after it exists (the 100 Hz task may be up to one period behind the frame).
  if (encoder_.empty() || encoder_.newest().t < t_image) {
    if (auto s = sample_encoder(now); !s) return s;
  }
  return track(image, t_image, now);
}

hal::Status UnitRuntime::track(const vision::ImageView& image, hal::TimePoint t_image,
                               hal::TimePoint now) {
  auto& detector = *detectors_[cycle_.target()];
  SWARMLOC_TRY_ASSIGN(auto det, detector.detect(image, t_image));
  // Until the target is locked, iterate on the same image (the thesis's detector keeps
  // iterating on the last image while no new one has arrived).
  for (int k = 1; k < config_.acquire_iterations && cycle_.phase() != TargetPhase::measure; ++k) {
    SWARMLOC_TRY_ASSIGN(det, detector.detect(image, t_image));
  }
  if (det.detected) ++stats_.detections;
  auto ctl = controller_->update(det, now);
  const auto& searched = controller_->search_stats();
  stats_.searches = searched.searches;
  stats_.hinted_searches = searched.hinted;
  stats_.hint_first_stop_hits = searched.found_at_hint;
  stats_.hint_fallbacks = searched.hint_exhausted;
  if (!ctl) {
    log(LogLevel::debug, fmt::format("controller: {}", ctl.error().describe()));
    return {};
  }
  const TargetPhase before = cycle_.phase();
  const bool tracked = det.detected && ctl->mode == control::ControlMode::track;
  const bool centred = std::abs(ctl->error_rad) < config_.lock_error_rad;
  const bool measure = cycle_.observe(tracked, ctl->mode == control::ControlMode::search, centred);
  if (cycle_.phase() != before)
    log(LogLevel::debug, fmt::format("{}: {} -> {}", current_target(), to_string(before),
                                     to_string(cycle_.phase())));
  if (measure) pending_.push_back({t_image, ctl->error_rad, cycle_.target()});
  if (cycle_.timed_out(now)) next_target(false);
  return {};
}

void UnitRuntime::resolve_pending(hal::TimePoint now) {
  while (!pending_.empty()) {
    const PendingImage p = pending_.front();
    if (p.target != cycle_.target()) {
      pending_.pop_front();
      continue;
    }
    const sensing::Lookup enc = encoder_.at(p.t);
    const sensing::Lookup lid = lidar_.at(p.t);
    const bool waiting = (!enc && enc.reason() == sensing::NoData::future) ||
                         (!lid && (lid.reason() == sensing::NoData::future ||
                                   lid.reason() == sensing::NoData::empty));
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
    if (!publish(p, enc.value(), lid.value(), *t_swarm)) continue;
    if (cycle_.reading_published()) {
      next_target(true);
      return;
    }
  }
}

bool UnitRuntime::publish(const PendingImage& p, double encoder_steps, double lidar_cm,
                          double t_swarm) {
  const auto& target = config_.targets[p.target];
  const auto& model = config_.lidar_model_or_default();
  const double d_mm = model.to_mm(lidar_cm);  // f⁻¹ (§3.4.2.1)
  transport::Measurement m;
  m.header.unit = config_.unit;
  m.header.epoch = epoch_;
  m.header.seq = seq_;
  m.header.t = t_swarm;
  m.target = target.id;
  m.rho = d_mm + target.radius_mm;  // ρ = d + R (docs/estimation.md)
  m.theta = dxl::wrap_angle((encoder_steps - config_.zero_step) * dxl::kRadPerStep + p.bearing_rad);
  m.sigma_rho = model.sigma_mm(d_mm);  // σ_dM / k
  m.sigma_theta = config_.angle_sigma_rad.at(d_mm);
  if (auto s = transport_.publish(m); !s) {
    ++stats_.publish_failures;
    log(LogLevel::warn, fmt::format("publish: {}", s.error().describe()));
    return false;
  }
  ++seq_;
  ++stats_.measurements;
  last_measurement_ = m;
  if (listener_) listener_(m);
  return true;
}

hal::Result<hal::TimePoint> UnitRuntime::step() {
  const auto now = clock_.now();
  switch (state_) {
    case State::unconfigured:
    case State::finished:
      return hal::make_error(
          ErrorKind::invalid_argument,
          fmt::format("unit {}: step() in state {}", config_.unit, to_string(state_)));
    case State::inactive:
      transport_.poll(std::chrono::milliseconds(0));
      return std::min(now + 100ms, sync_step(now));
    case State::error:
      transport_.poll(std::chrono::milliseconds(0));
      (void)sync_step(now);
      return recover(now);
    case State::active:
      break;
  }
  return step_active(now);
}

hal::Result<hal::TimePoint> UnitRuntime::step_active(hal::TimePoint now) {
  transport_.poll(std::chrono::milliseconds(0));
  const hal::TimePoint next_sync = sync_step(now);
  if (encoder_task_.take(now)) {
    if (auto s = sample_encoder(now); !s) {
      device_error(s.error(), "servo");
      return recovery_.next_attempt();
    }
  }
  if (lidar_task_.take(now)) {
    if (auto s = sample_lidar(clock_.now()); !s)
      log(LogLevel::debug, fmt::format("lidar buffer: {}", s.error().describe()));
  }
  if (frame_task_.take(now)) {
    if (auto s = process_frame(clock_.now()); !s) {
      // The frame task reads the encoder too: an alert seen there is the servo's error.
      device_error(s.error(), recovery_.reboot_needed() ? "servo" : "camera");
      return recovery_.next_attempt();
    }
  }
  resolve_pending(clock_.now());
  return std::min({encoder_task_.next(), lidar_task_.next(), frame_task_.next(), next_sync});
}

hal::TimePoint UnitRuntime::sync_step(hal::TimePoint now) {
  const hal::TimePoint next = time_->step(now);
  watch_sync(now);
  return next;
}

hal::Status UnitRuntime::run_until(hal::TimePoint until) {
  while (state_ != State::finished && clock_.now() < until) {
    SWARMLOC_TRY_ASSIGN(const auto next, step());
    clock_.sleep_until(std::min(next, until));
  }
  return {};
}

}  // namespace swarmloc::runtime
