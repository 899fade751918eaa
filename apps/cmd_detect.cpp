// swarmloc detect --image FILE: the thesis §3.3.2 particle detector (or the OpenCV baseline) on
// one still image, iterating on the same frame as the thesis does when no new frame arrives;
// --device /dev/videoN or sim: runs it on a camera's frames instead, one per iteration.
#include <fmt/core.h>

#include <memory>
#include <optional>

#include "camera_source.hpp"
#include "cli.hpp"
#include "swarmloc/camera/camera.hpp"
#include "swarmloc/camera/camera_session.hpp"
#include "swarmloc/vision/opencv_baseline.hpp"
#include "swarmloc/vision/particle_detector.hpp"
#include "unit_devices.hpp"

namespace swarmloc::app {

namespace {

struct DetectOptions {
  std::string image;
  std::string device;  // instead of image: a V4L2 node or sim:
  std::uint32_t width = 1920, height = 1080;
  std::string config;
  std::string target;
  std::optional<int> upper_hue, lower_hue;
  int hue_tolerance = 12;
  int iterations = 30;
  std::optional<int> particles;
  std::optional<std::uint64_t> seed;
  bool baseline = false;
  bool json = false;
};

vision::HsvRange around(vision::HsvRange r, int hue, int tol) {
  r.h_min = static_cast<std::uint8_t>((hue - tol + 180) % 180);  // may wrap: red around 0
  r.h_max = static_cast<std::uint8_t>((hue + tol) % 180);
  return r;
}

// The detector settings and colours: the unit's (`detector:`, and the colours of --target,
// landmark: or the first target) with --config, else the built-in ones; `from` says whose.
std::optional<vision::ParticleDetectorConfig> detector_config(const DetectOptions& o,
                                                              std::string& from) {
  vision::ParticleDetectorConfig cfg;
  from = "built-in default";
  if (o.config.empty()) {
    if (!o.target.empty()) {
      print_error(o.json, "detect", "invalid_argument", "--target needs --config unit.yaml");
      exit_with(kExitUsage);
    }
    return cfg;
  }
  const auto unit = load_unit_or_exit("detect", o.config, o.json);
  cfg = unit.detector;
  auto look = landmark_to_look_for(unit, o.target);
  if (look) {
    cfg.colours = look->colours;
    from = look->from + " of " + o.config;
  } else if (!(o.upper_hue && o.lower_hue) || !o.target.empty()) {
    print_error(o.json, "detect", look.error());
    exit_with(kExitUsage);
  }
  return cfg;
}

// Frames from --device (a V4L2 node or sim:, camera_source.hpp), one per detector step, in
// the mode nearest --width x --height; MJPEG is decoded first.
struct DeviceFrames {
  camera::CameraSession session;
  cv::Mat bgr;
  DeviceFrames(const DetectOptions& o, const vision::LandmarkColours& colours)
      : session(
            camera_factory(o.device, colours, o.width, o.height),
            [&o] {
              camera::SessionConfig c;
              c.mode.width = o.width;
              c.mode.height = o.height;
              return c;
            }(),
            hal::SystemClock::instance()) {}
  // The next frame as an image the detector reads, or the error that ended the stream.
  hal::Result<vision::ImageView> next() {
    SWARMLOC_TRY_ASSIGN(const auto f, session.next_frame(hal::SystemClock::instance().now() +
                                                         std::chrono::seconds(2)));
    if (auto v = vision::view_of(f)) return *v;
    SWARMLOC_TRY(camera::decode_to_bgr(f, bgr));
    return vision::ImageView{bgr.data, vision::PixelFormat::bgr24, bgr.cols, bgr.rows,
                             static_cast<int>(bgr.step)};
  }
};

// What the detector reads: the still of --image, or --device's frames.
struct Source {
  cv::Mat img;
  std::optional<DeviceFrames> device;
  vision::ImageView view{};
};

void open_source(const DetectOptions& o, const vision::LandmarkColours& colours, Source& s) {
  if (!o.image.empty()) {
    auto loaded = camera::load_image_bgr(o.image);
    if (!loaded) {
      print_error(o.json, "detect", loaded.error());  // exists (checked) but not an image
      exit_with(kExitFailure);
    }
    s.img = std::move(loaded).value();
    s.view = {s.img.data, vision::PixelFormat::bgr24, s.img.cols, s.img.rows,
              static_cast<int>(s.img.step)};
    return;
  }
  s.device.emplace(o, colours);
  if (auto st = s.device->session.open(); !st) {
    print_error(o.json, "detect", st.error());
    exit_with(st.error().kind == hal::ErrorKind::invalid_argument ? kExitUsage : kExitNoDevice);
  }
}

void run_detect(const DetectOptions& o) {
  if (o.image.empty() == o.device.empty()) {
    print_error(o.json, "detect", "invalid_argument",
                "give exactly one of --image FILE and --device /dev/videoN|sim:");
    exit_with(kExitUsage);
  }
  std::string from;
  auto cfg = detector_config(o, from);
  if (o.upper_hue || o.lower_hue) from += ", hue from the command line";
  if (o.upper_hue) cfg->colours.upper = around(cfg->colours.upper, *o.upper_hue, o.hue_tolerance);
  if (o.lower_hue) cfg->colours.lower = around(cfg->colours.lower, *o.lower_hue, o.hue_tolerance);
  if (o.particles) cfg->particles = *o.particles;
  if (o.seed) cfg->seed = *o.seed;
  if (auto s = cfg->validate(); !s) {
    print_error(o.json, "detect", s.error());
    exit_with(kExitUsage);
  }
  Source src;
  open_source(o, cfg->colours, src);
  auto& device = src.device;
  auto& view = src.view;
  std::unique_ptr<vision::Detector> det;
  if (o.baseline)
    det = std::make_unique<vision::OpenCvBaselineDetector>(
        vision::OpenCvBaselineConfig{cfg->colours});
  else
    det = std::make_unique<vision::ParticleDetector>(*cfg);
  vision::Detection d;
  const int n = o.baseline ? 1 : o.iterations;
  for (int i = 0; i < n; ++i) {
    if (device) {  // a new frame for every step, as the unit's detector runs
      auto v = device->next();
      if (!v) {
        print_error(o.json, "detect", v.error());
        exit_with(kExitNoDevice);
      }
      view = *v;
    }
    auto r = det->detect(view, hal::TimePoint{});
    if (!r) {
      print_error(o.json, "detect", r.error());
      exit_with(kExitFailure);
    }
    d = *r;
  }
  if (o.json) {
    print_json({{"detected", d.detected},
                {"x", d.x},
                {"y", d.y},
                {"spread", d.spread_px},
                {"size", d.size_px},
                {"support", d.support},
                {"iterations", n},
                {"detector", std::string(det->name())},
                {"colours_from", from},
                {"width", view.width},
                {"height", view.height}},
               true);
  } else if (d.detected) {
    fmt::print(
        "landmark at ({:.1f}, {:.1f}) px, spread {:.1f} px, size {:.1f} px ({} after {} "
        "iterations; colours: {})\n",
        d.x, d.y, d.spread_px, d.size_px, det->name(), n, from);
  } else {
    fmt::print(
        "no landmark (spread {:.1f} px, {} matching samples; {} after {} iterations; colours: "
        "{})\n",
        d.spread_px, d.support, det->name(), n, from);
  }
  if (!d.detected) exit_with(kExitNotFound);
}

// The defaults --help shows: the built-in colours and the detector settings a unit.yaml can set.
std::string detect_footer() {
  const vision::LandmarkColours c;
  const vision::ParticleDetectorConfig d;
  return fmt::format(
      "Colours: with --config, those of --target ID, else of the config's landmark: section, else "
      "of its\nfirst target. Without --config the built-in landmark (green over red, thesis Fig. "
      "3.11):\n  upper: {}\n  lower: {}   (hue in OpenCV's [0, 179]; min > max wraps across "
      "179 -> 0)\n--upper-hue/--lower-hue replace a band's hue by HUE +- --hue-tolerance.\n"
      "Detector: the config's detector: section, else particles {}, seed {}, min_support {}, "
      "detect_spread_px {}\n(every setting: docs/runtime.md, \"unit.yaml keys\").",
      describe(c.upper), describe(c.lower), d.particles, d.seed, d.min_support, d.detect_spread_px);
}

}  // namespace

void register_detect(CLI::App& root) {
  auto o = std::make_shared<DetectOptions>();
  auto* cmd = root.add_subcommand(
      "detect", "Find the two-colour landmark on a still image or a camera (thesis §3.3.2)");
  cmd->footer(detect_footer());
  cmd->add_option("--image", o->image, "Image file (PNG, JPEG, ...)")->check(CLI::ExistingFile);
  cmd->add_option("--device", o->device,
                  "Camera instead of --image: V4L2 node, or sim: (the simulated camera, a "
                  "landmark in the detector's colours 2 m ahead); one new frame per iteration");
  cmd->add_option("--width", o->width, "--device: frame width (nearest mode)")
      ->capture_default_str();
  cmd->add_option("--height", o->height, "--device: frame height (nearest mode)")
      ->capture_default_str();
  cmd->add_option("--config", o->config,
                  "unit.yaml (read as `swarmloc unit` reads it): its detector: settings and "
                  "landmark colours")
      ->check(CLI::ExistingFile);
  cmd->add_option("--target", o->target,
                  "Look for this target's colours (a targets: id of --config)");
  cmd->add_option("--upper-hue", o->upper_hue, "Hue of the upper section, OpenCV [0, 179]")
      ->check(CLI::Range(0, 179));
  cmd->add_option("--lower-hue", o->lower_hue, "Hue of the lower section, OpenCV [0, 179]")
      ->check(CLI::Range(0, 179));
  cmd->add_option("--hue-tolerance", o->hue_tolerance,
                  "Half width of the hue ranges set by --*-hue")
      ->capture_default_str()
      ->check(CLI::Range(1, 89));
  cmd->add_option("--iterations", o->iterations, "Detector steps on the image")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--particles", o->particles,
                  "Number of particles (default: detector.particles of --config, else 4000 as in "
                  "the thesis)")
      ->check(CLI::Range(10, 1000000));
  cmd->add_option("--seed", o->seed,
                  "Random seed, deterministic output (default: detector.seed of --config, else 1)")
      ->check(whole_number(0, kMaxSeed));
  cmd->add_flag("--baseline", o->baseline, "Use the OpenCV full-frame baseline instead");
  cmd->add_flag("--json", o->json, "Print {\"detected\", \"x\", \"y\", \"spread\", ...} in pixels");
  cmd->callback([o] { run_detect(*o); });
}

}  // namespace swarmloc::app
