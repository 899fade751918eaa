#include "swarmloc/harness/harness.hpp"

#include "swarmloc/hal/mapped_clock.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <thread>

namespace swarmloc::harness {

namespace {
using hal::ErrorKind;
using namespace std::chrono_literals;

}  // namespace

hal::TimePoint ClockModel::local_of(hal::TimePoint world) const {
  const auto since = (world - w0).count();
  const auto skew =
      static_cast<hal::Duration::rep>(std::llround(drift * static_cast<double>(since)));
  return world + offset + hal::Duration{skew};
}

hal::TimePoint ClockModel::world_of(hal::TimePoint local) const {
  const auto d = static_cast<double>((local - w0 - offset).count());
  hal::TimePoint w =
      w0 + hal::Duration{static_cast<hal::Duration::rep>(std::ceil(d / (1.0 + drift)))};
  while (local_of(w) < local) w += hal::Duration{1};  // rounding: never short of `local`
  return w;
}

vision::HsvRange colour_range(const sim::Hsv& c) {
  // ±5 hue units keeps the thesis palette apart (pink 168 vs red 0, magenta 155); lighting and
  // sensor noise move S and V far more than H, so those get generous floors.
  const int lo = (c.h + 180 - 5) % 180, hi = (c.h + 5) % 180;
  vision::HsvRange r;
  r.h_min = static_cast<std::uint8_t>(lo);
  r.h_max = static_cast<std::uint8_t>(hi);
  r.s_min = static_cast<std::uint8_t>(std::max(60, c.s - 110));
  r.s_max = 255;
  r.v_min = static_cast<std::uint8_t>(std::max(40, c.v - 120));
  r.v_max = 255;
  return r;
}

runtime::UnitConfig unit_config_for(const sim::World& world, const sim::UnitSpec& unit,
                                    const UnitPlan& plan, const HarnessOptions& options) {
  runtime::UnitConfig c;
  c.unit = unit.id;
  c.servo_endpoint = {runtime::EndpointScheme::sim, "", {}};
  c.lidar_endpoint = {runtime::EndpointScheme::sim, "", {}};
  c.camera_endpoint = {runtime::EndpointScheme::sim, "", {}};
  c.zero_step = unit.noise.servo_zero_step;  // the calibrated zero step (§3.4.2.2)
  c.require_schedule = plan.require_schedule;
  c.readings_per_target = plan.readings_per_target;
  c.target_timeout_s = options.target_timeout_s;
  c.exposure_ms = options.exposure_ms;
  if (options.camera_latency_calibrated)
    c.camera_latency_ms =
        options.exposure_ms / 2 + unit.noise.camera_latency_ms;  // what `camera latency` finds
  c.camera_width = world.camera().width;
  c.camera_height = world.camera().height;
  c.controller.image_width = static_cast<int>(world.camera().width);
  c.controller.hfov_rad = world.camera().hfov_rad;
  c.controller.centre_column_px = (world.camera().width - 1) / 2.0;
  c.detector.seed = options.seed * 1000003 + std::hash<std::string>{}(unit.id) % 1000;
  // The unit's own characterization (§3.4.2): in simulation the twin follows the same model.
  auto& model = c.lidar_model.emplace(unit.noise.lidar);
  model.unit = unit.id;
  c.angle_sigma_rad = unit.noise.angle.sigma_rad;
  for (const auto& id : plan.targets) {
    runtime::TargetConfig t;
    t.id = id;
    const sim::LandmarkLook* look = nullptr;
    if (const auto* u = world.unit(id)) look = &u->look;
    for (const auto& l : world.landmarks())
      if (l.id == id) look = &l.look;
    if (look) {
      t.colours.upper = colour_range(look->top);
      t.colours.lower = colour_range(look->bottom);
      t.radius_mm = look->radius_mm;
    }
    c.targets.push_back(std::move(t));
  }
  return c;
}

struct Harness::Unit {
  std::string id;
  runtime::UnitConfig config;  // to start it again (restart_unit)
  // The unit's own time line: its runtime and its devices' blocking I/O (bus transactions,
  // LiDAR acquisitions, waits for a frame) advance it, not the world clock. It is brought up
  // to the world clock before each step. With one shared clock, every unit's I/O would take
  // every other unit's time: 20 units sampled their encoders at 29 Hz instead of 100.
  std::unique_ptr<hal::ManualClock> clock;
  ClockModel model;                       // its clock against the world's (the base's)
  std::unique_ptr<hal::MappedClock> nic;  // its clock at the world's now: receive stamps
  std::unique_ptr<hal::MappedClock>
      world_view;  // the world at its clock's now: what its devices see
  std::unique_ptr<SimUnitDevices> devices;
  std::unique_ptr<transport::InProcessEndpoint> endpoint;
  std::unique_ptr<runtime::UnitRuntime> runtime;
  hal::TimePoint next{};
  bool paused = false;
};

hal::Status Harness::in_unit_time(Unit& u, const std::function<hal::Status()>& work) {
  u.clock->advance_to(u.model.local_of(world_.clock().now()));
  world_.set_view_clock(u.world_view.get());
  auto s = work();
  world_.set_view_clock(nullptr);
  return s;
}

Harness::Harness(sim::World& world, HarnessOptions options)
    : world_(world), options_(std::move(options)), bus_(transport::InProcessBus::create()) {}

Harness::~Harness() {
  for (auto& u : units_) u->runtime->stop();
  if (units_.empty()) return;
  const auto t = runtime_totals();
  const base::BaseStats b = base_ ? base_->stats() : base::BaseStats{};
  options_.log(
      runtime::LogLevel::info, "harness",
      fmt::format(
          "searches: {}, {} at a pointing hint ({} found at the hinted stop, {} went on blind); "
          "visits: {} completed, {} timed out; base: {} hints sent, {} withheld ({} without the "
          "unit's "
          "heading, {} without the target's position, {} too vague)",
          t.searches, t.hinted_searches, t.hint_first_stop_hits, t.hint_fallbacks,
          t.targets_completed, t.targets_timed_out, b.hints_sent, b.hints_withheld,
          b.hints_no_heading, b.hints_no_target, b.hints_too_vague));
}

runtime::RuntimeStats Harness::runtime_totals() const {
  runtime::RuntimeStats t;
  for (const auto& u : units_) {
    const auto& s = u->runtime->stats();
    t.frames += s.frames;
    t.detections += s.detections;
    t.encoder_samples += s.encoder_samples;
    t.lidar_readings += s.lidar_readings;
    t.lidar_invalid += s.lidar_invalid;
    t.lidar_not_scheduled += s.lidar_not_scheduled;
    t.measurements += s.measurements;
    t.measurements_dropped += s.measurements_dropped;
    t.measurements_unsynced += s.measurements_unsynced;
    t.lidar_unsynced += s.lidar_unsynced;
    t.publish_failures += s.publish_failures;
    t.targets_completed += s.targets_completed;
    t.targets_timed_out += s.targets_timed_out;
    t.device_errors += s.device_errors;
    t.recoveries += s.recoveries;
    t.retargets += s.retargets;
    t.unknown_assigned += s.unknown_assigned;
    t.servo_hardware_errors += s.servo_hardware_errors;
    t.servo_reboots += s.servo_reboots;
    t.searches += s.searches;
    t.hinted_searches += s.hinted_searches;
    t.hint_first_stop_hits += s.hint_first_stop_hits;
    t.hint_fallbacks += s.hint_fallbacks;
  }
  return t;
}

record::Truth truth_of(const sim::World& world) {
  record::Truth t;
  for (const auto& u : world.units())
    if (auto p = world.unit_pose(u.id)) t.units[u.id] = *p;
  for (const auto& l : world.landmarks())
    if (auto p = world.landmark_position(l.id)) t.landmarks[l.id] = *p;
  return t;
}

hal::Result<std::unique_ptr<Harness>> Harness::create(sim::World& world,
                                                      std::vector<UnitPlan> plans,
                                                      HarnessOptions options) {
  std::unique_ptr<Harness> h(new Harness(world, std::move(options)));
  base::BaseConfig bc;
  bc.rate_hz = 1.0;
  bc.window_s = h->options_.window_s;
  bc.max_measurements = 1'000'000;
  bc.slot_s = 0.5;
  bc.assignment = h->options_.assignment;
  const auto& dep = h->options_.deployment;
  std::mt19937_64 clock_rng(h->options_.seed * 0x9e3779b97f4a7c15ULL + 0x5c10c);
  std::uniform_real_distribution<double> unit_interval(-1.0, 1.0);
  if (dep.latency_ms > 0 || dep.jitter_ms > 0 || dep.loss > 0)
    h->bus_->set_network(world.clock(),
                         transport::LinkModel{dep.latency_ms * 1e-3, dep.jitter_ms * 1e-3, dep.loss,
                                              0.2, h->options_.seed * 31 + 7});
  if (h->options_.threads > 1) h->pool_ = std::make_unique<parallel::Pool>(h->options_.threads);
  std::uint64_t k = 0;
  for (const auto& plan : plans) {
    const sim::UnitSpec* spec = world.unit(plan.id);
    if (!spec)
      return hal::make_error(ErrorKind::not_found,
                             fmt::format("harness: unit '{}' not in the world", plan.id));
    auto u = std::make_unique<Unit>();
    u->id = plan.id;
    // Two draws per unit whatever the deployment, so a unit's offset does not depend on
    // whether drift is modelled.
    const double offset_draw = unit_interval(clock_rng), drift_draw = unit_interval(clock_rng);
    u->model.w0 = world.clock().now();
    u->model.offset = std::chrono::duration_cast<hal::Duration>(
        std::chrono::duration<double>(offset_draw * dep.clock_offset_s));
    u->model.drift = drift_draw * dep.clock_drift_ppm * 1e-6;
    u->clock = std::make_unique<hal::ManualClock>(u->model.local_of(world.clock().now()));
    const ClockModel model = u->model;
    u->nic = std::make_unique<hal::MappedClock>(
        world.clock(), [model](hal::TimePoint w) { return model.local_of(w); });
    u->world_view = std::make_unique<hal::MappedClock>(
        *u->clock, [model](hal::TimePoint l) { return model.world_of(l); });
    u->devices = std::make_unique<SimUnitDevices>(world, *spec, h->options_.exposure_ms,
                                                  h->options_.seed * 7777 + ++k, u->clock.get());
    u->endpoint = h->bus_->connect(plan.id, 4096, u->nic.get());
    auto cfg = unit_config_for(world, *spec, plan, h->options_);
    SWARMLOC_TRY(cfg.validate());
    runtime::UnitDevices dev = u->devices->attach(cfg);
    u->config = cfg;
    u->runtime = std::make_unique<runtime::UnitRuntime>(std::move(cfg), dev, *u->endpoint,
                                                        *u->clock, h->options_.log, h->epochs_);
    u->devices->set_render_pool(h->pool_.get());
    u->runtime->set_detector_pool(h->pool_.get());
    h->units_.push_back(std::move(u));
  }
  for (const auto& spec : world.units()) {
    base::BaseUnit bu;
    bu.id = spec.id;
    if (spec.known) {
      auto p = world.unit_pose(spec.id);
      geometry::PoseGaussian g;
      g.mean = *p;
      bu.pose = g;
    }
    for (const auto& plan : plans)
      if (plan.id == spec.id) bu.targets = plan.targets;
    bc.units.push_back(std::move(bu));
  }
  for (const auto& l : world.landmarks()) bc.landmarks.push_back(l.id);
  for (auto& u : h->units_) {
    std::vector<SimUnitDevices*> peers;
    for (auto& o : h->units_)
      if (o != u) peers.push_back(o->devices.get());
    u->devices->set_peers(std::move(peers));
  }
  if (!h->options_.faults.empty()) {
    std::vector<std::string> ids;
    for (const auto& plan : plans) ids.push_back(plan.id);
    SWARMLOC_TRY(sim::check_fault_units(h->options_.faults, ids));
    h->faults_ = std::make_unique<FaultInjector>(h->options_.faults);
  }
  SWARMLOC_TRY_ASSIGN(auto est,
                      plugin_host::Estimator::open(h->options_.plugin, h->options_.plugin_params));
  h->base_endpoint_ = h->bus_->connect("base", 1 << 20, &world.clock());
  transport::Transport* base_transport = h->base_endpoint_.get();
  if (const auto& log = h->options_.record) {
    bc.estimator = {h->options_.plugin, h->options_.plugin_params};
    nlohmann::json fields = h->options_.record_header;
    fields["source"] = "sim";
    fields["t0_ns"] = record::to_ns(world.start());
    fields["base"] = base::base_config_json(bc);
    SWARMLOC_TRY(log->header(fields));
    h->recording_ =
        std::make_unique<record::RecordingTransport>(*h->base_endpoint_, world.clock(), log);
    base_transport = h->recording_.get();
  }
  h->base_ = std::make_unique<base::BaseStation>(std::move(bc), std::move(est), *base_transport,
                                                 world.clock(), h->options_.log, h->epochs_);
  return h;
}

hal::Status Harness::start() {
  SWARMLOC_TRY(base_->start());
  (void)base_->step();  // the first schedule goes out before any unit wants to fire
  for (auto& u : units_) {
    SWARMLOC_TRY(in_unit_time(*u, [&]() -> hal::Status {
      auto configured = u->runtime->configure();
      return configured ? u->runtime->activate() : configured;
    }));
    u->next = u->clock->now();
  }
  return {};
}

hal::Result<bool> Harness::run_until(const std::function<bool()>& done, hal::Duration max) {
  auto& clock = world_.clock();
  const auto until = clock.now() + max;
  const auto wall0 = std::chrono::steady_clock::now();
  const auto sim0 = clock.now();
  while (!done()) {
    if (clock.now() >= until) return false;
    bus_->release_due();
    if (clock.now() >= next_sync_sample_) {
      sample_sync_errors();
      next_sync_sample_ = clock.now() + 1s;
    }
    if (faults_) SWARMLOC_TRY(faults_->on_step(*this));
    hal::TimePoint next = base_->step();
    if (faults_) {
      faults_->watch(*this);
      next = std::min(next, faults_->next_due(*this));
    }
    for (auto& u : units_) {
      if (u->paused) continue;
      const hal::TimePoint due = u->model.world_of(u->next);
      if (clock.now() >= due) {
        hal::Result<hal::TimePoint> r = hal::TimePoint{};
        (void)in_unit_time(*u, [&] {
          r = u->runtime->step();
          return hal::Status{};
        });
        SWARMLOC_TRY_ASSIGN(u->next, std::move(r));
      }
      next = std::min(next, u->model.world_of(u->next));
    }
    if (const auto d = bus_->next_due()) next = std::min(next, *d);
    if (options_.on_step) options_.on_step(*this);
    if (options_.realtime) {
      std::this_thread::sleep_until(wall0 + (std::max(next, clock.now()) - sim0));
    }
    clock.advance_to(std::min(next, until));
  }
  return true;
}

void Harness::set_paused(std::string_view id, bool paused) {
  for (auto& u : units_)
    if (u->id == id && u->paused != paused) {
      u->paused = paused;
      if (!paused) u->next = u->model.local_of(world_.clock().now());
    }
}

hal::Status Harness::restart_unit(std::string_view id) {
  for (auto& u : units_) {
    if (u->id != id) continue;
    auto listener = u->runtime->measurement_listener();
    u->runtime.reset();  // the old process is gone, its endpoint with it
    u->endpoint.reset();
    u->endpoint = bus_->connect(u->id, 4096, u->nic.get());
    runtime::UnitDevices dev =
        u->devices->attach(u->config);  // the new process opens the camera anew
    u->runtime = std::make_unique<runtime::UnitRuntime>(u->config, dev, *u->endpoint, *u->clock,
                                                        options_.log, epochs_);
    if (listener) u->runtime->set_measurement_listener(std::move(listener));
    u->runtime->set_detector_pool(pool_.get());
    SWARMLOC_TRY(in_unit_time(*u, [&]() -> hal::Status {
      auto configured = u->runtime->configure();
      return configured ? u->runtime->activate() : configured;
    }));
    u->next = u->clock->now();
    return {};
  }
  return hal::make_error(ErrorKind::not_found,
                         fmt::format("harness: restart of unit '{}': no such unit", id));
}

void Harness::sample_sync_errors() {
  for (auto& u : units_) {
    if (u->paused) continue;
    const hal::TimePoint local = u->clock->now();
    const auto estimate = u->runtime->swarm_seconds(local);
    if (!estimate) continue;
    // The truth: the base's clock (the world's) at the instant the unit's clock reads `local`.
    const double err = *estimate - timesync::seconds_of(u->model.world_of(local));
    sync_errors_.all.push_back(err);
    sync_errors_.per_unit[u->id].push_back(err);
  }
}

const ClockModel& Harness::clock_model(std::string_view id) const {
  for (const auto& u : units_)
    if (u->id == id) return u->model;
  return units_.front()->model;
}

const std::vector<FaultRecord>& Harness::fault_records() const {
  static const std::vector<FaultRecord> none;
  return faults_ ? faults_->records() : none;
}

runtime::UnitRuntime& Harness::runtime(std::string_view id) {
  for (auto& u : units_)
    if (u->id == id) return *u->runtime;
  return *units_.front()->runtime;
}

SimUnitDevices& Harness::devices(std::string_view id) {
  for (auto& u : units_)
    if (u->id == id) return *u->devices;
  return *units_.front()->devices;
}

std::vector<std::string> Harness::unit_ids() const {
  std::vector<std::string> ids;
  for (const auto& u : units_) ids.push_back(u->id);
  return ids;
}

}  // namespace swarmloc::harness
