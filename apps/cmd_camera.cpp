// swarmloc camera list | formats | capture | info | calibrate-centre | latency: camera bring-up
// (V4L2 + See3CAM HID), the camera-centre calibration of thesis §3.4.1, and the calibration of
// the driver's frame-stamp offset with the unit's own head and a landmark.
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <memory>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "camera_source.hpp"
#include "cli.hpp"
#include "swarmloc/camera/camera_session.hpp"
#include "swarmloc/camera/see3cam.hpp"
#include "swarmloc/config/yaml_edit.hpp"
#include "swarmloc/control/head_servo.hpp"
#include "swarmloc/control/servo_controller.hpp"
#include "swarmloc/dynamixel/angle.hpp"
#include "swarmloc/hal/linux/usb_enum.hpp"
#include "swarmloc/hal/linux/v4l2_video.hpp"
#include "swarmloc/harness/harness.hpp"
#include "swarmloc/harness/sim_devices.hpp"
#include "swarmloc/runtime/config.hpp"
#include "swarmloc/runtime/hardware.hpp"
#include "swarmloc/sensing/measurement_buffer.hpp"
#include "swarmloc/sim/scenario.hpp"
#include "swarmloc/vision/particle_detector.hpp"
#include "unit_devices.hpp"

namespace swarmloc::app {

namespace {

using hal::PixelFormat;

std::optional<PixelFormat> parse_format(const std::string& s) {
  for (auto f : {PixelFormat::uyvy, PixelFormat::yuyv, PixelFormat::mjpeg})
    if (s == hal::to_string(f) ||
        (s.size() == 4 && std::equal(s.begin(), s.end(), std::string(hal::to_string(f)).begin(),
                                     [](char a, char b) { return std::toupper(a) == b; })))
      return f;
  return std::nullopt;
}

struct CommonOptions {
  std::string config;
  std::string device = "/dev/video0";
  std::string format;
  std::uint32_t width = 1920, height = 1080;
  double fps = 30;
  bool no_lock = false;
  std::int32_t exposure = 150;
  std::int32_t white_balance = 4600;
  bool json = false;
};

camera::SessionConfig session_config(const CommonOptions& o) {
  camera::SessionConfig c;
  c.mode.width = o.width;
  c.mode.height = o.height;
  c.mode.fps = o.fps;
  if (!o.format.empty()) {
    auto f = parse_format(o.format);
    if (!f) throw CLI::ValidationError("--format", "'" + o.format + "' is not UYVY, YUYV or MJPG");
    c.mode.formats = {*f};
  }
  if (o.no_lock)
    c.colour_lock.reset();
  else
    c.colour_lock = camera::ColourLock{o.exposure, o.white_balance};
  return c;
}

// --config: the options not given on the command line from the unit's camera: section.
void apply_camera_config(const CLI::App& cmd, CommonOptions& o, const runtime::UnitConfig& cfg) {
  const CameraSettings s = camera_settings(cfg);
  if (!given(cmd, "--device")) o.device = s.device;
  if (!given(cmd, "--width")) o.width = s.width;
  if (!given(cmd, "--height")) o.height = s.height;
  if (!given(cmd, "--exposure")) o.exposure = s.exposure_100us;
}

// The unit config of --config (none without it), its camera: section applied to `o`.
std::optional<runtime::UnitConfig> with_unit_camera(const CLI::App& cmd, CommonOptions& o) {
  if (o.config.empty()) return std::nullopt;
  auto cfg = load_unit_or_exit("camera " + cmd.get_name(), o.config, o.json);
  apply_camera_config(cmd, o, cfg);
  return cfg;
}

void add_device_option(CLI::App* cmd, CommonOptions& o) {
  cmd->add_option(
         "--device", o.device,
         "V4L2 node, or sim: (the simulated camera)" + config_default("camera.endpoint v4l2:PATH"))
      ->capture_default_str();
}

void add_common(CLI::App* cmd, CommonOptions& o, std::string_view config_help) {
  cmd->add_option("--config", o.config, std::string(config_help))->check(CLI::ExistingFile);
  add_device_option(cmd, o);
  cmd->add_option("--format", o.format, "UYVY, YUYV or MJPG (default: best enumerated)");
  cmd->add_option("--width", o.width, "Frame width" + config_default("camera.width"))
      ->capture_default_str();
  cmd->add_option("--height", o.height, "Frame height" + config_default("camera.height"))
      ->capture_default_str();
  cmd->add_option("--fps", o.fps, "Frame rate")->capture_default_str();
  cmd->add_option("--exposure", o.exposure,
                  "Locked exposure, 100 us units" + config_default("camera.exposure_ms x 10"))
      ->capture_default_str();
  cmd->add_option("--white-balance", o.white_balance, "Locked white balance, K")
      ->capture_default_str();
  cmd->add_flag("--no-lock", o.no_lock, "Leave auto exposure / white balance on");
  cmd->add_flag("--json", o.json, "JSON output");
}

void cmd_list(bool json) {
  auto devs = hal::sys::list_v4l2_devices();
  if (!devs) {
    print_error(json, "camera list", devs.error());
    exit_with(kExitFailure);
  }
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& d : *devs)
    arr.push_back({{"path", d.path}, {"card", d.card}, {"driver", d.driver}, {"bus", d.bus_info}});
  if (json) {
    print_json({{"cameras", arr}});
    return;
  }
  if (devs->empty()) fmt::print("no V4L2 capture devices\n");
  for (const auto& d : *devs) fmt::print("{}  {} ({}, {})\n", d.path, d.card, d.driver, d.bus_info);
}

// `--device sim:`: the simulated camera's one mode (camera_source.hpp).
void cmd_formats_sim(const std::string& device, bool json) {
  auto cam = camera_factory(device)();
  if (!cam) {
    print_error(json, "camera formats", cam.error());
    exit_with(kExitUsage);
  }
  auto modes = (*cam)->modes();
  if (!modes) {
    print_error(json, "camera formats", modes.error());
    exit_with(kExitFailure);
  }
  nlohmann::json arr = nlohmann::json::array();
  if (!json) fmt::print("simulated camera (bench)\n");
  for (const auto& m : *modes) {
    nlohmann::json fps = nlohmann::json::array();
    std::string rates;
    for (const auto& i : m.intervals) {
      fps.push_back(i.fps());
      rates += fmt::format(" {:.2f}", i.fps());
    }
    arr.push_back({{"format", hal::to_string(m.format)},
                   {"width", m.width},
                   {"height", m.height},
                   {"fps", fps}});
    if (!json)
      fmt::print("  {} {}x{} fps:{}\n", hal::to_string(m.format), m.width, m.height, rates);
  }
  if (json) print_json({{"device", device}, {"card", "simulated camera"}, {"modes", arr}});
}

void cmd_formats(const std::string& device, bool json) {
  if (is_sim_camera(device)) return cmd_formats_sim(device, json);
  auto cam = hal::sys::V4l2VideoSource::open(device);
  if (!cam) {
    print_error(json, "camera formats", cam.error());
    exit_with(kExitNoDevice);
  }
  auto modes = (*cam)->modes();
  if (!modes) {
    print_error(json, "camera formats", modes.error());
    exit_with(kExitFailure);
  }
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& m : *modes) {
    nlohmann::json fps = nlohmann::json::array();
    for (const auto& i : m.intervals) fps.push_back(i.fps());
    arr.push_back({{"format", hal::to_string(m.format)},
                   {"width", m.width},
                   {"height", m.height},
                   {"fps", fps}});
  }
  if (json) {
    print_json({{"device", device}, {"card", (*cam)->info().card}, {"modes", arr}});
    return;
  }
  fmt::print("{}\n", (*cam)->describe());
  for (const auto& m : *modes) {
    std::string rates;
    for (const auto& i : m.intervals) rates += fmt::format(" {:.2f}", i.fps());
    fmt::print("  {} {}x{} fps:{}\n", hal::to_string(m.format), m.width, m.height, rates);
  }
}

void cmd_capture(const CommonOptions& o, int count, const std::string& out_dir) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    print_error(o.json, "camera capture", "io", "cannot create " + out_dir + ": " + ec.message());
    exit_with(kExitUsage);
  }
  camera::CameraSession cam(camera_factory(o.device, {}, o.width, o.height), session_config(o),
                            hal::SystemClock::instance());
  if (auto s = cam.open(); !s) {
    print_error(o.json, "camera capture", s.error());
    exit_with(kExitNoDevice);
  }
  const auto& vc = cam.video_config();
  if (!o.json)
    fmt::print("{} {}x{} @ {:.2f} fps\n", hal::to_string(vc.format), vc.width, vc.height,
               vc.interval.fps());
  cv::Mat bgr;
  for (int i = 0; i < count;) {
    auto f = cam.next_frame(hal::SystemClock::instance().now() + std::chrono::seconds(2));
    if (!f) {
      // The session reopens after an unplug, and after camera.reopen_after_timeouts timeouts.
      if (f.error().kind == hal::ErrorKind::disconnected) continue;
      if (f.error().kind == hal::ErrorKind::timeout) {
        if (!o.json) fmt::print(stderr, "camera capture: {}\n", f.error().describe());
        continue;
      }
      print_error(o.json, "camera capture", f.error());
      exit_with(kExitFailure);
    }
    if (auto s = camera::decode_to_bgr(*f, bgr); !s) {
      print_error(o.json, "camera capture", s.error());
      continue;
    }
    const std::string file = fmt::format("{}/frame_{:06d}.png", out_dir, f->sequence);
    cv::imwrite(file, bgr);
    if (o.json)
      print_json({{"file", file},
                  {"sequence", f->sequence},
                  {"timestamp_ns", f->timestamp.time_since_epoch().count()},
                  {"dropped_before", f->dropped_before}},
                 true);
    ++i;
  }
  const auto st = cam.stats();
  if (o.json)
    print_json({{"frames", st.frames},
                {"dropped", st.dropped},
                {"corrupt", st.corrupt},
                {"skipped_stale", st.skipped_stale},
                {"reconnects", cam.reconnects()},
                {"stream_restarts", st.stream_restarts},
                {"timeout_reopens", st.timeout_reopens}},
               true);
  else
    fmt::print(
        "{} frames written to {} ({} dropped, {} corrupt, {} stale skipped, {} reconnects, {} "
        "stream restarts, "
        "{} reopens after timeouts)\n",
        count, out_dir, st.dropped, st.corrupt, st.skipped_stale, cam.reconnects(),
        st.stream_restarts, st.timeout_reopens);
}

void cmd_info(bool json) {
  auto hid = hal::sys::make_hidapi_enumerator();
  if (!hid) {
    print_error(json, "camera info", hid.error());
    exit_with(kExitFailure);
  }
  auto list = (*hid)->list(camera::kEconVendorId, 0);
  if (!list || list->empty()) {
    print_error(json, "camera info", "not_found", "no e-con (VID 0x2560) HID interface found");
    exit_with(kExitNoDevice);
  }
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& info : *list) {
    auto dev = (*hid)->open(info);
    if (!dev) {
      print_error(json, "camera info", dev.error());
      continue;
    }
    camera::See3Cam cam(**dev);
    auto fw = cam.firmware_version();
    auto id = cam.unique_id();
    nlohmann::json j{{"path", info.path},
                     {"product", info.product},
                     {"product_id", fmt::format("{:04x}", info.product_id)}};
    j["firmware"] = fw ? nlohmann::json(fw->to_string()) : nlohmann::json(fw.error().describe());
    j["unique_id"] =
        id ? nlohmann::json(fmt::format("{:08x}", *id)) : nlohmann::json(id.error().describe());
    arr.push_back(j);
    if (!json)
      fmt::print("{} {} (pid {:04x}): firmware {}, unique id {}\n", info.path, info.product,
                 info.product_id, j["firmware"].get<std::string>(),
                 j["unique_id"].get<std::string>());
  }
  if (json) print_json({{"see3cam", arr}});
}

constexpr const char* kCentreCmd = "camera calibrate-centre";

// The detector calibrate-centre runs: the unit's detector: settings and the colours of
// --target (else landmark:, else the first target) with --config, else the built-in ones.
vision::ParticleDetectorConfig centre_detector(const CommonOptions& o,
                                               const std::optional<runtime::UnitConfig>& unit,
                                               const std::string& target) {
  if (!unit) {
    if (!target.empty())
      throw CLI::ValidationError("--target", "needs --config unit.yaml (a target of its targets:)");
    return {};
  }
  vision::ParticleDetectorConfig cfg = unit->detector;
  auto look = landmark_to_look_for(*unit, target);
  if (!look) {
    print_error(o.json, kCentreCmd, look.error());
    exit_with(kExitUsage);
  }
  cfg.colours = look->colours;
  return cfg;
}

// p_c and the width it was measured at into camera: of unit.yaml, in place (comments and key
// order kept, config/yaml_edit.hpp); refused unless `swarmloc unit` reads the result.
hal::Status write_centre(const std::string& config, double centre_px, int width) {
  return config::set_scalars_in_file(
      config,
      {{"camera", "centre_column_px", fmt::format("{:.1f}", centre_px)},
       {"camera", "image_width", fmt::format("{}", width)}},
      [&](const std::string& text) -> hal::Status {
        SWARMLOC_TRY(runtime::parse_unit_config(text, config));
        return {};
      });
}

// The landmark's column in each of `frames` frames it was detected in, after a warm-up, from
// `image` or else the live camera; `width` is the frames' width.
std::vector<double> centre_columns(const CommonOptions& o, const std::string& image, int frames,
                                   vision::ParticleDetector& det, int& width) {
  std::vector<double> xs;
  const auto feed = [&](const vision::ImageView& v, hal::TimePoint t) {
    auto d = det.detect(v, t);
    if (d && d->detected) xs.push_back(d->x);
    width = v.width;
  };
  constexpr int kWarmup = 30;  // let the particles converge before averaging (same frame or live)
  if (!image.empty()) {
    auto img = camera::load_image_bgr(image);
    if (!img) {
      print_error(o.json, "camera calibrate-centre", img.error());  // exists, not an image
      exit_with(kExitFailure);
    }
    const vision::ImageView v{img->data, PixelFormat::bgr24, img->cols, img->rows,
                              static_cast<int>(img->step)};
    for (int i = 0; i < kWarmup; ++i) (void)det.detect(v, {});
    for (int i = 0; i < frames; ++i) feed(v, {});
  } else {
    camera::CameraSession cam(camera_factory(o.device, det.config().colours, o.width, o.height),
                              session_config(o), hal::SystemClock::instance());
    if (auto s = cam.open(); !s) {
      print_error(o.json, "camera calibrate-centre", s.error());
      exit_with(kExitNoDevice);
    }
    cv::Mat bgr;
    for (int i = 0; i < kWarmup + frames; ++i) {
      auto f = cam.next_frame(hal::SystemClock::instance().now() + std::chrono::seconds(2));
      if (!f) continue;
      auto v = vision::view_of(*f);
      if (!v) {  // MJPEG: decode first
        if (!camera::decode_to_bgr(*f, bgr)) continue;
        v = vision::ImageView{bgr.data, PixelFormat::bgr24, bgr.cols, bgr.rows,
                              static_cast<int>(bgr.step)};
      }
      if (i < kWarmup)
        (void)det.detect(*v, f->timestamp);
      else
        feed(*v, f->timestamp);
    }
  }
  return xs;
}

// Thesis §3.4.1: with a stationary landmark detected and the laser spot checked to sit on it
// (turn the head step by step with `swarmloc dxl` until it does), the landmark's column is the
// camera centre p_c the servo controller aims at.
void cmd_calibrate_centre(const CLI::App& cmd, CommonOptions& o, const std::string& image,
                          int frames, const std::string& target, bool write) {
  const std::string& config = o.config;
  if (write && config.empty())
    throw CLI::ValidationError("--write", "needs --config unit.yaml to write p_c into");
  const auto unit = with_unit_camera(cmd, o);
  vision::ParticleDetector det(centre_detector(o, unit, target));
  int width = 0;
  const std::vector<double> xs = centre_columns(o, image, frames, det, width);
  if (xs.size() < static_cast<std::size_t>(std::max(1, frames / 2))) {
    print_error(o.json, "camera calibrate-centre", "not_found",
                fmt::format("landmark detected in only {} of {} frames; check colours and lighting",
                            xs.size(), frames));
    exit_with(kExitFailure);
  }
  double mean = 0;
  for (double x : xs) mean += x;
  mean /= static_cast<double>(xs.size());
  double var = 0;
  for (double x : xs) var += (x - mean) * (x - mean);
  const double sd = std::sqrt(var / static_cast<double>(xs.size()));
  if (write) {
    if (auto s = write_centre(config, mean, width); !s) {
      print_error(o.json, kCentreCmd, s.error());
      exit_with(s.error().kind == hal::ErrorKind::invalid_argument ? kExitUsage : kExitFailure);
    }
  }
  if (o.json)
    print_json({{"centre_column_px", mean},
                {"stddev_px", sd},
                {"frames", xs.size()},
                {"image_width", width},
                {"written", write},
                {"config", config}},
               true);
  else
    fmt::print("p_c = {:.1f} px (sd {:.2f} px over {} frames of {} px){}\n", mean, sd, xs.size(),
               width, write ? " -> camera.centre_column_px, camera.image_width in " + config : "");
}

// ---- camera latency -------------------------------------------------------------------------
//
// The driver's stamp is late by δ = stamp − mid-exposure (uvcvideo: exposure/2 plus the
// camera's latency, docs/bringup-camera.md). With the landmark and the unit still, the head
// sweeping at ω puts the landmark at a bearing read at the stamp of
//   θ = (enc(stamp) − zero_step)·kRadPerStep + pixel bearing = θ0 + ω·δ,
// because the encoder has turned ω·δ further than it had when the image was exposed: the
// sweeps in both directions at several speeds fit θ0 and δ by least squares.

struct LatencyOptions {
  std::string config;
  std::string target;
  double sweep_deg = 10;
  std::vector<double> speeds_deg_s{15, 30, 45};
  int sweeps = 2;
  bool write = false;
  bool json = false;
};

struct LatencySample {
  double omega_rad_s = 0;
  double bearing_rad = 0;
};

struct LatencyFit {
  double latency_ms = 0, sigma_ms = 0, theta0_rad = 0, residual_mrad = 0;
  std::size_t samples = 0;
};

// θ = θ0 + ω·δ by ordinary least squares; σ of δ from the residuals.
std::optional<LatencyFit> fit_latency(const std::vector<LatencySample>& s) {
  if (s.size() < 10) return std::nullopt;
  double mw = 0, mb = 0;
  for (const auto& x : s) mw += x.omega_rad_s, mb += x.bearing_rad;
  mw /= static_cast<double>(s.size());
  mb /= static_cast<double>(s.size());
  double sww = 0, swb = 0;
  for (const auto& x : s)
    sww += (x.omega_rad_s - mw) * (x.omega_rad_s - mw),
        swb += (x.omega_rad_s - mw) * (x.bearing_rad - mb);
  if (!(sww > 0)) return std::nullopt;
  const double delta = swb / sww;
  double rss = 0;
  for (const auto& x : s) {
    const double r = x.bearing_rad - (mb + delta * (x.omega_rad_s - mw));
    rss += r * r;
  }
  const double var = rss / static_cast<double>(s.size() - 2);
  LatencyFit f;
  f.latency_ms = delta * 1e3;
  f.sigma_ms = std::sqrt(var / sww) * 1e3;
  f.theta0_rad = mb - delta * mw;
  f.residual_mrad = std::sqrt(var) * 1e3;
  f.samples = s.size();
  return f;
}

// camera.latency_ms into unit.yaml in place (comments and key order kept,
// config/yaml_edit.hpp); refused unless `swarmloc unit` reads the result.
hal::Status write_latency_key(const std::string& path, double latency_ms) {
  return config::set_scalars_in_file(path,
                                     {{"camera", "latency_ms", fmt::format("{:.1f}", latency_ms)}},
                                     [&](const std::string& text) -> hal::Status {
                                       SWARMLOC_TRY(runtime::parse_unit_config(text, path));
                                       return {};
                                     });
}

std::vector<std::filesystem::path> latency_scenario_dirs() {
  return {"scenarios", std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios"};
}

// One latency measurement's encoder history and detections, filled by run() and turned into
// (ω, bearing) samples by resolve().
class LatencyRecorder {
 public:
  // ω is measured over ±kSlope around the stamp: a 1-step (1.5 mrad) encoder quantum over
  // 50 ms is 0.03 rad/s, small beside the sweep speeds.
  static constexpr hal::Duration kTick = std::chrono::milliseconds{10};
  static constexpr hal::Duration kSlope = std::chrono::milliseconds{50};

  LatencyRecorder(const std::string& src, const runtime::UnitConfig& cfg, runtime::UnitDevices dev,
                  hal::Clock& clock, vision::ParticleDetector& detector,
                  sensing::MeasurementBuffer& enc)
      : src_(src),
        cfg_(cfg),
        servo_(*dev.servo),
        cam_(*dev.camera),
        clock_(clock),
        detector_(detector),
        enc_(enc) {}

  // Encoder at 100 Hz, every frame through the detector, until `done` or `timeout`.
  hal::Status run(bool sweeping, std::optional<std::int32_t> goal, hal::Duration timeout);

  const std::vector<LatencySample>& samples() const { return samples_; }
  const std::vector<double>& still() const { return still_; }
  std::uint64_t frames() const { return frames_; }

 private:
  // Detector passes per frame. The particles trail a landmark moving across the image and the
  // trail reads as latency: in the simulator 1 pass gave +8.5 ms, 3 passes +2.6 ms, 10 passes
  // within 0.1 ms of 40 passes.
  static constexpr int kPasses = 10;
  struct Seen {
    hal::TimePoint stamp;
    double pixel_bearing_rad;
    bool sweeping;
  };

  std::string named(std::string_view what) const { return fmt::format("{}: {}", src_, what); }
  std::optional<double> angle_at(hal::TimePoint t) const;
  hal::Status detect_frame(bool sweeping, hal::TimePoint deadline);
  void resolve();

  const std::string& src_;
  const runtime::UnitConfig& cfg_;
  dxl::Xl430& servo_;
  hal::VideoSource& cam_;
  hal::Clock& clock_;
  vision::ParticleDetector& detector_;
  sensing::MeasurementBuffer& enc_;
  std::deque<Seen> seen_;
  std::vector<LatencySample> samples_;
  std::vector<double> still_;
  std::uint64_t frames_ = 0;
};

std::optional<double> LatencyRecorder::angle_at(hal::TimePoint t) const {
  auto l = enc_.at(t);
  if (!l) return std::nullopt;
  return (l.value() - cfg_.zero_step) * dxl::kRadPerStep;
}

void LatencyRecorder::resolve() {
  while (!seen_.empty() && !enc_.empty() && enc_.newest().t >= seen_.front().stamp + kSlope) {
    const Seen s = seen_.front();
    seen_.pop_front();
    const auto h = angle_at(s.stamp), h0 = angle_at(s.stamp - kSlope),
               h1 = angle_at(s.stamp + kSlope);
    if (!h || !h0 || !h1) continue;
    const double bearing = dxl::wrap_angle(*h + s.pixel_bearing_rad);
    const double secs = std::chrono::duration<double>(kSlope).count();
    const double w0 = dxl::wrap_angle(*h - *h0) / secs, w1 = dxl::wrap_angle(*h1 - *h) / secs;
    if (!s.sweeping) {
      still_.push_back(bearing);
    } else if (std::abs(w1 - w0) < 0.15 * std::max(std::abs(w0), std::abs(w1)) &&
               std::abs(w0 + w1) > 0.1) {
      samples_.push_back(
          {(w0 + w1) / 2, bearing});  // steady speed only: no turn-around in the window
    }
  }
}

// The next frame (waiting until `deadline`), through the detector; a timeout is no error.
hal::Status LatencyRecorder::detect_frame(bool sweeping, hal::TimePoint deadline) {
  auto f = cam_.next_frame(deadline);
  if (f) {
    ++frames_;
    SWARMLOC_TRY_ASSIGN(const auto view, vision::view_of(*f).with_context(named("camera")));
    hal::Result<vision::Detection> d = hal::make_error(hal::ErrorKind::not_found, "");
    // Several passes per frame: the particles settle on this image.
    for (int k = 0; k < kPasses; ++k) d = detector_.detect(view, f->timestamp);
    if (!d) return std::move(d).error().with_context(named("detector"));
    if (d->detected)
      seen_.push_back(
          {f->timestamp, control::column_to_bearing_rad(cfg_.controller, d->x), sweeping});
  } else if (f.error().kind != hal::ErrorKind::timeout) {
    return std::move(f).error().with_context(named("camera"));
  }
  return {};
}

hal::Status LatencyRecorder::run(bool sweeping, std::optional<std::int32_t> goal,
                                 hal::Duration timeout) {
  const auto end = clock_.now() + timeout;
  hal::TimePoint next = clock_.now();
  int settled = 0;
  while (clock_.now() < end) {
    SWARMLOC_TRY_ASSIGN(const std::int32_t p,
                        servo_.present_position_steps().with_context(named("servo")));
    const auto t = clock_.now();
    if (enc_.empty() || t > enc_.newest().t) SWARMLOC_TRY(enc_.push(t, static_cast<double>(p)));
    next += kTick;
    SWARMLOC_TRY(detect_frame(sweeping, std::max(next, clock_.now())));
    resolve();
    if (goal) settled = std::abs(p - *goal) <= 2 ? settled + 1 : 0;
    if (goal && settled >= 5) return {};
    clock_.sleep_until(next);
  }
  if (goal)
    return hal::make_error(hal::ErrorKind::timeout,
                           fmt::format("{}: servo: goal step {} not reached", src_, *goal));
  return {};
}

// Both directions at every speed, `o.sweeps` times, over ±o.sweep_deg around `centre`.
hal::Status sweep_latency(const LatencyOptions& o, const runtime::UnitConfig& cfg,
                          dxl::Xl430& servo, LatencyRecorder& rec, double centre) {
  auto named = [&](std::string_view what) { return fmt::format("{}: {}", o.config, what); };
  const double amp = o.sweep_deg * std::numbers::pi / 180;
  const auto goal_steps = [&](double head_rad) {
    return static_cast<std::int32_t>(
        std::lround(cfg.zero_step + dxl::wrap_angle(head_rad) / dxl::kRadPerStep));
  };
  const std::int32_t lo = goal_steps(centre - amp), hi = goal_steps(centre + amp);
  for (int round = 0; round < o.sweeps; ++round) {
    for (double v_deg : o.speeds_deg_s) {
      const double v = v_deg * std::numbers::pi / 180;
      // Profile Velocity (112) is in 0.229 rpm units (e-manual); 0 = as fast as it can.
      const auto units = static_cast<std::uint32_t>(
          std::max(1L, std::lround(v / (0.229 * 2 * std::numbers::pi / 60))));
      SWARMLOC_TRY(servo.set_profile(0, 0).with_context(named("servo")));
      SWARMLOC_TRY(servo.set_goal_position_steps(lo).with_context(named("servo")));
      SWARMLOC_TRY(rec.run(false, lo, std::chrono::seconds{5}));
      SWARMLOC_TRY(servo.set_profile(units, 0).with_context(named("servo")));
      const auto sweep_time =
          std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(4 * amp / v + 3));
      for (std::int32_t g : {hi, lo}) {
        SWARMLOC_TRY(servo.set_goal_position_steps(g).with_context(named("servo")));
        SWARMLOC_TRY(rec.run(true, g, sweep_time));
      }
    }
  }
  return {};
}

// The sweeps themselves, on whichever devices the config's endpoints chose.
hal::Result<LatencyFit> measure_latency(const LatencyOptions& o, const runtime::UnitConfig& cfg,
                                        runtime::UnitDevices dev, hal::Clock& clock,
                                        std::size_t target) {
  using namespace std::chrono_literals;
  const std::string& src = o.config;
  const std::string& target_id = cfg.targets[target].id;
  auto& servo = *dev.servo;
  auto& cam = *dev.camera;
  // "<config>: servo: <message>", kind and errno kept.
  auto named = [&](std::string_view what) { return fmt::format("{}: {}", src, what); };
  SWARMLOC_TRY(servo.probe().with_context(named("servo")));
  for (auto s : {servo.set_torque(false), servo.set_operating_mode(dxl::OperatingMode::position),
                 servo.set_profile(0, 0), servo.set_torque(true)})
    SWARMLOC_TRY(std::move(s).with_context(named("servo")));
  cam.stop();
  hal::VideoConfig vc;
  vc.width = cfg.camera_width;
  vc.height = cfg.camera_height;
  SWARMLOC_TRY(cam.start(vc).with_context(named("camera")));
  vision::ParticleDetectorConfig dc = cfg.detector;
  dc.colours = cfg.targets[target].colours;
  SWARMLOC_TRY_ASSIGN(auto detector, vision::ParticleDetector::create(dc).with_context(
                                         fmt::format("{}: targets[{}]", src, target)));
  sensing::BufferConfig bc;
  bc.period = control::kStepsPerRev;  // steps live on the circle
  bc.max_gap = 35ms;                  // three missed 100 Hz reads
  bc.max_age = 3s;
  SWARMLOC_TRY_ASSIGN(auto enc, sensing::MeasurementBuffer::create(bc));
  LatencyRecorder rec(src, cfg, dev, clock, detector, enc);

  // The landmark where the head stands: its bearing fixes the sweep's centre.
  SWARMLOC_TRY(rec.run(false, std::nullopt, 1500ms));
  const std::vector<double>& still = rec.still();
  if (still.size() < 10)
    return hal::make_error(
        hal::ErrorKind::not_found,
        fmt::format("{}: target {} seen in {} of {} frames with the head still: it must be in view "
                    "(turn the head towards it, e.g. with `swarmloc dxl`), and lit",
                    src, target_id, still.size(), rec.frames()));
  double centre = 0;
  for (double b : still) centre += b;
  centre /= static_cast<double>(still.size());
  SWARMLOC_TRY(sweep_latency(o, cfg, servo, rec, centre));
  SWARMLOC_TRY(rec.run(false, std::nullopt,
                       2 * LatencyRecorder::kSlope));  // the encoder after the last frames
  cam.stop();
  auto fit = fit_latency(rec.samples());
  if (!fit)
    return hal::make_error(
        hal::ErrorKind::not_found,
        fmt::format("{}: target {} seen in only {} frames at a steady sweep speed; need 10", src,
                    target_id, rec.samples().size()));
  return *fit;
}

constexpr const char* kLatencyCmd = "camera latency";

// The index of --target among the config's targets (the first when --target is not given).
std::size_t latency_target(const LatencyOptions& o, const runtime::UnitConfig& cfg) {
  std::size_t target = 0;
  if (!o.target.empty()) {
    const auto it = std::find_if(cfg.targets.begin(), cfg.targets.end(),
                                 [&](const auto& t) { return t.id == o.target; });
    if (it == cfg.targets.end()) {
      print_error(o.json, kLatencyCmd, "invalid_argument",
                  fmt::format("{}: targets: no target '{}'", o.config, o.target));
      exit_with(kExitUsage);
    }
    target = static_cast<std::size_t>(it - cfg.targets.begin());
  }
  return target;
}

// The unit's simulated devices in the world of sim.scenario, on the world clock.
hal::Result<LatencyFit> latency_on_sim(const LatencyOptions& o, runtime::UnitConfig& cfg,
                                       std::size_t target) {
  constexpr const char* kCmd = kLatencyCmd;
  auto bad = [&](const std::string& key, const std::string& why) {
    print_error(o.json, kCmd, "invalid_argument", fmt::format("{}: {}: {}", o.config, key, why));
    exit_with(kExitUsage);
  };
  if (cfg.sim_scenario.empty())
    bad("sim.scenario", "sim: endpoints need the scenario whose world to simulate");
  auto sc = sim::find_scenario(cfg.sim_scenario, latency_scenario_dirs());
  if (!sc) bad("sim.scenario", sc.error().message);
  auto world = sc->build_world(0);
  if (!world) {
    print_error(o.json, kCmd, world.error());
    exit_with(kExitFailure);
  }
  const sim::UnitSpec* spec = world->unit(cfg.unit);
  if (!spec) bad("unit", fmt::format("'{}' is not a unit of scenario {}", cfg.unit, sc->name));
  harness::UnitPlan plan{cfg.unit, {}, cfg.readings_per_target, cfg.require_schedule};
  for (const auto& t : cfg.targets) plan.targets.push_back(t.id);
  const auto from_world = harness::unit_config_for(*world, *spec, plan, {});
  for (std::size_t i = 0; i < cfg.targets.size(); ++i)
    if (!cfg.targets[i].colours_given) cfg.targets[i].colours = from_world.targets[i].colours;
  harness::SimUnitDevices devices(*world, *spec, cfg.exposure_ms, cfg.sim_seed);
  return measure_latency(o, cfg, devices.attach(cfg), world->clock(), target);
}

hal::Result<LatencyFit> latency_on_hardware(const LatencyOptions& o, const runtime::UnitConfig& cfg,
                                            std::size_t target) {
  auto& clock = hal::SystemClock::instance();
  auto hw = runtime::HardwareDevices::open(cfg, clock);
  if (!hw) {
    print_error(o.json, kLatencyCmd, hw.error());
    exit_with(hw.error().kind == hal::ErrorKind::invalid_argument ? kExitUsage : kExitNoDevice);
  }
  return measure_latency(o, cfg, (*hw)->devices(), clock, target);
}

void print_latency(const LatencyOptions& o, const LatencyFit& fit, const std::string& target_id) {
  if (o.json) {
    print_json({{"latency_ms", fit.latency_ms},
                {"sigma_ms", fit.sigma_ms},
                {"theta0_rad", fit.theta0_rad},
                {"residual_mrad", fit.residual_mrad},
                {"samples", fit.samples},
                {"target", target_id},
                {"written", o.write},
                {"config", o.config}},
               true);
  } else {
    fmt::print(
        "camera latency (driver stamp - mid-exposure) = {:.1f} ms (sigma {:.1f} ms) from {} frames "
        "of {} "
        "(bearing residual {:.2f} mrad){}\n",
        fit.latency_ms, fit.sigma_ms, fit.samples, target_id, fit.residual_mrad,
        o.write ? " -> camera.latency_ms in " + o.config : "");
  }
}

void cmd_latency(const LatencyOptions& o) {
  constexpr const char* kCmd = kLatencyCmd;
  auto cfg = runtime::load_unit_config(o.config);
  if (!cfg) {
    print_error(o.json, kCmd, cfg.error());
    exit_with(kExitUsage);
  }
  const std::size_t target = latency_target(o, *cfg);
  auto simulated = runtime::all_simulated(*cfg);
  if (!simulated) {
    print_error(o.json, kCmd, simulated.error());
    exit_with(kExitUsage);
  }
  hal::Result<LatencyFit> fit = hal::make_error(hal::ErrorKind::unsupported, "");
  if (*simulated)
    fit = latency_on_sim(o, *cfg, target);
  else
    fit = latency_on_hardware(o, *cfg, target);
  if (!fit) {
    print_error(o.json, kCmd, fit.error());
    exit_with(fit.error().kind == hal::ErrorKind::not_found ? kExitFailure : kExitNoDevice);
  }
  if (o.write) {
    if (auto s = write_latency_key(o.config, fit->latency_ms); !s) {
      print_error(o.json, kCmd, s.error());
      exit_with(kExitFailure);
    }
  }
  print_latency(o, *fit, cfg->targets[target].id);
}

// list, formats, capture and info: the bring-up subcommands.
void add_bring_up_commands(CLI::App* cam) {
  auto list_json = std::make_shared<bool>(false);
  auto* list = cam->add_subcommand("list", "V4L2 capture devices");
  list->add_flag("--json", *list_json, "JSON output");
  list->callback([list_json] { cmd_list(*list_json); });

  auto fo = std::make_shared<CommonOptions>();
  auto* formats =
      cam->add_subcommand("formats", "Every format x size x frame rate the camera enumerates");
  formats->add_option("--config", fo->config, "unit.yaml: --device from its camera.endpoint")
      ->check(CLI::ExistingFile);
  add_device_option(formats, *fo);
  formats->add_flag("--json", fo->json, "JSON output");
  formats->callback([fo, formats] {
    (void)with_unit_camera(*formats, *fo);
    cmd_formats(fo->device, fo->json);
  });

  auto co = std::make_shared<CommonOptions>();
  auto count = std::make_shared<int>(10);
  auto out = std::make_shared<std::string>();
  auto* capture = cam->add_subcommand("capture", "Write N frames as PNG with their timestamps");
  add_common(capture, *co, "unit.yaml: --device, --width, --height, --exposure from its camera:");
  capture->add_option("--count", *count, "Frames to write")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  capture->add_option("--out", *out, "Output directory")->required();
  capture->callback([co, count, out, capture] {
    (void)with_unit_camera(*capture, *co);
    cmd_capture(*co, *count, *out);
  });

  auto info_json = std::make_shared<bool>(false);
  auto* info = cam->add_subcommand("info", "See3CAM firmware version and unique id over HID");
  info->add_flag("--json", *info_json, "JSON output");
  info->callback([info_json] { cmd_info(*info_json); });
}

void add_calibrate_centre_command(CLI::App* cam) {
  auto ko = std::make_shared<CommonOptions>();
  struct Calib {
    std::string image, target;
    int frames = 30;
    bool write = false;
  };
  auto k = std::make_shared<Calib>();
  auto* calib = cam->add_subcommand(
      "calibrate-centre", "Find p_c (thesis §3.4.1): landmark stationary, laser spot on it");
  add_common(calib, *ko,
             "unit.yaml (read as `swarmloc unit` reads it): the camera: options, its detector: "
             "settings and landmark colours; --write puts p_c here");
  calib->add_option("--image", k->image, "Use a still image instead of the camera")
      ->check(CLI::ExistingFile);
  calib->add_option("--frames", k->frames, "Frames to average")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  calib->add_option("--target", k->target,
                    "Look for this target's colours (default: the config's landmark:, else its "
                    "first target)");
  calib->add_flag("--write", k->write,
                  "Write camera.centre_column_px and camera.image_width into --config (its "
                  "comments and key order kept; a second --write updates them)");
  calib->callback([ko, k, calib] {
    cmd_calibrate_centre(*calib, *ko, k->image, k->frames, k->target, k->write);
  });
}

void add_latency_command(CLI::App* cam) {
  auto lo = std::make_shared<LatencyOptions>();
  auto* lat = cam->add_subcommand("latency",
                                  "Calibrate camera.latency_ms, the offset from the driver's frame "
                                  "stamp to the image's mid-exposure instant");
  lat->footer(
      "Procedure: the head sweeps +-SWEEP degrees around a landmark (a target of the config) at "
      "each speed,\n"
      "in both directions, while the encoder is read at 100 Hz and every frame goes through the "
      "detector.\n"
      "The landmark's bearing at the frame's stamp, (enc(stamp) - zero_step)*kRadPerStep + pixel "
      "bearing,\n"
      "reads theta0 + omega*latency: a least-squares fit over the sweep speeds omega gives the "
      "latency and\n"
      "its sigma. Assumptions: the unit and the landmark stay still; the landmark is in view where "
      "the head\n"
      "stands when the command starts (turn it there with `swarmloc dxl`) and within +-SWEEP of "
      "the centre\n"
      "of the image; the servo keeps the profile speed; the lighting does not change. The result "
      "holds for\n"
      "this camera, driver (uvcvideo hwtimestamps) and exposure: measure again after changing any "
      "of them.\n"
      "With sim: endpoints it runs on the simulated devices of the config's sim.scenario world.");
  lat->add_option("--config", lo->config, "unit.yaml (endpoints, zero step, camera, targets)")
      ->required()
      ->check(CLI::ExistingFile);
  lat->add_option("--target", lo->target,
                  "Target id to sweep across (default: the config's first)");
  lat->add_option("--sweep-deg", lo->sweep_deg,
                  "Sweep amplitude, degrees either side of the landmark")
      ->check(in_range(2.0, 25.0))
      ->capture_default_str();
  lat->add_option("--speeds", lo->speeds_deg_s, "Sweep speeds, deg/s (XL430 profile velocity)")
      ->check(in_range(2.0, 120.0))
      ->capture_default_str();
  lat->add_option("--sweeps", lo->sweeps, "Back-and-forth sweeps per speed")
      ->check(CLI::Range(1, 20))
      ->capture_default_str();
  lat->add_flag("--write", lo->write,
                "Write camera.latency_ms into --config (its comments and key order kept)");
  lat->add_flag("--json", lo->json, "JSON output");
  lat->callback([lo] { cmd_latency(*lo); });
}

}  // namespace

void register_camera(CLI::App& root) {
  auto* cam = root.add_subcommand(
      "camera", "Camera bring-up: list, formats, capture, See3CAM info, p_c calibration");
  cam->require_subcommand(1);
  add_bring_up_commands(cam);
  add_calibrate_centre_command(cam);
  add_latency_command(cam);
}

}  // namespace swarmloc::app
