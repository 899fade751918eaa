// swarmloc detect --image FILE: the thesis §3.3.2 particle detector (or the OpenCV baseline) on
// one still image, iterating on the same frame as the thesis does when no new frame arrives;
// --device /dev/videoN or sim: runs it on a camera's frames instead, one per iteration.
#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <memory>
#include <optional>

#include "camera_source.hpp"
#include "cli.hpp"
#include "swarmloc/camera/camera.hpp"
#include "swarmloc/camera/camera_session.hpp"
#include "swarmloc/vision/config.hpp"
#include "swarmloc/vision/opencv_baseline.hpp"
#include "swarmloc/vision/particle_detector.hpp"

namespace swarmloc::app {

namespace {

struct DetectOptions {
  std::string image;
  std::string device;  // instead of image: a V4L2 node or sim:
  std::uint32_t width = 1920, height = 1080;
  std::string config;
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
      print_error(o.json, "detect", loaded.error());
      exit_with(kExitNoDevice);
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
  YAML::Node landmark;
  if (!o.config.empty()) {
    try {
      landmark = YAML::LoadFile(o.config)["landmark"];
    } catch (const YAML::Exception& e) {
      print_error(o.json, "detect", "invalid_argument", o.config + ": " + e.what());
      exit_with(kExitUsage);
    }
  }
  auto cfg = vision::particle_detector_config_from_yaml(landmark);
  if (!cfg) {
    print_error(o.json, "detect", cfg.error());
    exit_with(kExitUsage);
  }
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
                {"width", view.width},
                {"height", view.height}},
               true);
  } else if (d.detected) {
    fmt::print(
        "landmark at ({:.1f}, {:.1f}) px, spread {:.1f} px, size {:.1f} px ({} after {} "
        "iterations)\n",
        d.x, d.y, d.spread_px, d.size_px, det->name(), n);
  } else {
    fmt::print("no landmark (spread {:.1f} px, {} matching samples; {} after {} iterations)\n",
               d.spread_px, d.support, det->name(), n);
  }
  if (!d.detected) exit_with(kExitFailure);
}

}  // namespace

void register_detect(CLI::App& root) {
  auto o = std::make_shared<DetectOptions>();
  auto* cmd = root.add_subcommand(
      "detect", "Find the two-colour landmark on a still image or a camera (thesis §3.3.2)");
  cmd->add_option("--image", o->image, "Image file (PNG, JPEG, ...)")->check(CLI::ExistingFile);
  cmd->add_option("--device", o->device,
                  "Camera instead of --image: V4L2 node, or sim: (the simulated camera, a "
                  "landmark in the detector's colours 2 m ahead); one new frame per iteration");
  cmd->add_option("--width", o->width, "--device: frame width (nearest mode)")
      ->capture_default_str();
  cmd->add_option("--height", o->height, "--device: frame height (nearest mode)")
      ->capture_default_str();
  cmd->add_option("--config", o->config,
                  "Unit config whose `landmark:` section sets colours and detector")
      ->check(CLI::ExistingFile);
  cmd->add_option("--upper-hue", o->upper_hue, "Hue of the upper section, OpenCV [0, 179]")
      ->check(CLI::Range(0, 179));
  cmd->add_option("--lower-hue", o->lower_hue, "Hue of the lower section, OpenCV [0, 179]")
      ->check(CLI::Range(0, 179));
  cmd->add_option("--hue-tolerance", o->hue_tolerance,
                  "Half width of the hue ranges set by --*-hue")
      ->check(CLI::Range(1, 89));
  cmd->add_option("--iterations", o->iterations, "Detector steps on the image")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--particles", o->particles, "Number of particles (thesis: 4000)")
      ->check(CLI::Range(10, 1000000));
  cmd->add_option("--seed", o->seed, "Random seed (deterministic output)");
  cmd->add_flag("--baseline", o->baseline, "Use the OpenCV full-frame baseline instead");
  cmd->add_flag("--json", o->json, "Print {\"detected\", \"x\", \"y\", \"spread\", ...} in pixels");
  cmd->callback([o] { run_detect(*o); });
}

}  // namespace swarmloc::app
