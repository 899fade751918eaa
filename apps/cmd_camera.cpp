// swarmloc camera list | formats | capture | info | calibrate-centre: camera bring-up
// (V4L2 + See3CAM HID) and the camera-centre calibration of thesis §3.4.1.
#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "cli.hpp"
#include "swarmloc/camera/camera_session.hpp"
#include "swarmloc/camera/see3cam.hpp"
#include "swarmloc/hal/linux/usb_enum.hpp"
#include "swarmloc/hal/linux/v4l2_video.hpp"
#include "swarmloc/vision/config.hpp"
#include "swarmloc/vision/particle_detector.hpp"

namespace swarmloc::app {

namespace {

using hal::PixelFormat;

std::optional<PixelFormat> parse_format(const std::string& s) {
  for (auto f : {PixelFormat::uyvy, PixelFormat::yuyv, PixelFormat::mjpeg})
    if (s == hal::to_string(f) || (s.size() == 4 && std::equal(s.begin(), s.end(), std::string(hal::to_string(f)).begin(),
                                                             [](char a, char b) { return std::toupper(a) == b; })))
      return f;
  return std::nullopt;
}

camera::VideoFactory v4l2_factory(const std::string& path) {
  return [path]() -> hal::Result<std::unique_ptr<hal::VideoSource>> {
    auto s = hal::sys::V4l2VideoSource::open(path);
    if (!s) return std::move(s).error();
    return std::unique_ptr<hal::VideoSource>(std::move(*s));
  };
}

struct CommonOptions {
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
  if (o.no_lock) c.colour_lock.reset();
  else c.colour_lock = camera::ColourLock{o.exposure, o.white_balance};
  return c;
}

void add_common(CLI::App* cmd, CommonOptions& o) {
  cmd->add_option("--device", o.device, "V4L2 node")->capture_default_str();
  cmd->add_option("--format", o.format, "UYVY, YUYV or MJPG (default: best enumerated)");
  cmd->add_option("--width", o.width, "Frame width")->capture_default_str();
  cmd->add_option("--height", o.height, "Frame height")->capture_default_str();
  cmd->add_option("--fps", o.fps, "Frame rate")->capture_default_str();
  cmd->add_option("--exposure", o.exposure, "Locked exposure, 100 us units")->capture_default_str();
  cmd->add_option("--white-balance", o.white_balance, "Locked white balance, K")->capture_default_str();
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

void cmd_formats(const std::string& device, bool json) {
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
    arr.push_back({{"format", hal::to_string(m.format)}, {"width", m.width}, {"height", m.height}, {"fps", fps}});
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
    exit_with(kExitFailure);
  }
  camera::CameraSession cam(v4l2_factory(o.device), session_config(o), hal::SystemClock::instance());
  if (auto s = cam.open(); !s) {
    print_error(o.json, "camera capture", s.error());
    exit_with(kExitNoDevice);
  }
  const auto& vc = cam.video_config();
  if (!o.json)
    fmt::print("{} {}x{} @ {:.2f} fps\n", hal::to_string(vc.format), vc.width, vc.height, vc.interval.fps());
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
      print_json({{"file", file}, {"sequence", f->sequence}, {"timestamp_ns", f->timestamp.time_since_epoch().count()},
                  {"dropped_before", f->dropped_before}},
                 true);
    ++i;
  }
  const auto st = cam.stats();
  if (o.json)
    print_json({{"frames", st.frames}, {"dropped", st.dropped}, {"corrupt", st.corrupt},
                {"skipped_stale", st.skipped_stale}, {"reconnects", cam.reconnects()},
                {"stream_restarts", st.stream_restarts}, {"timeout_reopens", st.timeout_reopens}},
               true);
  else
    fmt::print("{} frames written to {} ({} dropped, {} corrupt, {} stale skipped, {} reconnects, {} stream restarts, "
               "{} reopens after timeouts)\n",
               count, out_dir, st.dropped, st.corrupt, st.skipped_stale, cam.reconnects(), st.stream_restarts,
               st.timeout_reopens);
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
    nlohmann::json j{{"path", info.path}, {"product", info.product}, {"pid", fmt::format("{:04x}", info.product_id)}};
    j["firmware"] = fw ? nlohmann::json(fw->to_string()) : nlohmann::json(fw.error().describe());
    j["unique_id"] = id ? nlohmann::json(fmt::format("{:08x}", *id)) : nlohmann::json(id.error().describe());
    arr.push_back(j);
    if (!json)
      fmt::print("{} {} (pid {:04x}): firmware {}, unique id {}\n", info.path, info.product, info.product_id,
                 j["firmware"].get<std::string>(), j["unique_id"].get<std::string>());
  }
  if (json) print_json({{"see3cam", arr}});
}

// Thesis §3.4.1: with a stationary landmark detected and the laser spot checked to sit on it
// (turn the head step by step with `swarmloc dxl` until it does), the landmark's column is the
// camera centre p_c the servo controller aims at.
void cmd_calibrate_centre(const CommonOptions& o, const std::string& image, int frames, const std::string& config,
                          bool write) {
  YAML::Node root;
  if (!config.empty()) {
    try {
      root = std::filesystem::exists(config) ? YAML::LoadFile(config) : YAML::Node(YAML::NodeType::Map);
    } catch (const YAML::Exception& e) {
      print_error(o.json, "camera calibrate-centre", "invalid_argument", config + ": " + e.what());
      exit_with(kExitUsage);
    }
  }
  auto cfg = vision::particle_detector_config_from_yaml(root["landmark"]);
  if (!cfg) {
    print_error(o.json, "camera calibrate-centre", cfg.error());
    exit_with(kExitUsage);
  }
  vision::ParticleDetector det(*cfg);
  std::vector<double> xs;
  int width = 0;
  const auto feed = [&](const vision::ImageView& v, hal::TimePoint t) {
    auto d = det.detect(v, t);
    if (d && d->detected) xs.push_back(d->x);
    width = v.width;
  };
  constexpr int kWarmup = 30;  // let the particles converge before averaging (same frame or live)
  if (!image.empty()) {
    auto img = camera::load_image_bgr(image);
    if (!img) {
      print_error(o.json, "camera calibrate-centre", img.error());
      exit_with(kExitNoDevice);
    }
    const vision::ImageView v{img->data, PixelFormat::bgr24, img->cols, img->rows, static_cast<int>(img->step)};
    for (int i = 0; i < kWarmup; ++i) (void)det.detect(v, {});
    for (int i = 0; i < frames; ++i) feed(v, {});
  } else {
    camera::CameraSession cam(v4l2_factory(o.device), session_config(o), hal::SystemClock::instance());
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
        v = vision::ImageView{bgr.data, PixelFormat::bgr24, bgr.cols, bgr.rows, static_cast<int>(bgr.step)};
      }
      if (i < kWarmup) (void)det.detect(*v, f->timestamp);
      else feed(*v, f->timestamp);
    }
  }
  if (xs.size() < static_cast<std::size_t>(std::max(1, frames / 2))) {
    print_error(o.json, "camera calibrate-centre", "not_found",
                fmt::format("landmark detected in only {} of {} frames; check colours and lighting", xs.size(), frames));
    exit_with(kExitFailure);
  }
  double mean = 0;
  for (double x : xs) mean += x;
  mean /= static_cast<double>(xs.size());
  double var = 0;
  for (double x : xs) var += (x - mean) * (x - mean);
  const double sd = std::sqrt(var / static_cast<double>(xs.size()));
  if (write) {
    if (config.empty()) throw CLI::ValidationError("--write", "needs --config FILE to write p_c into");
    root["camera"]["centre_column_px"] = std::round(mean * 10) / 10;
    root["camera"]["image_width"] = width;
    std::ofstream out(config);
    out << YAML::Dump(root) << "\n";
    if (!out) {
      print_error(o.json, "camera calibrate-centre", "io", "cannot write " + config);
      exit_with(kExitFailure);
    }
  }
  if (o.json)
    print_json({{"centre_column_px", mean}, {"stddev_px", sd}, {"frames", xs.size()}, {"written", write},
                {"config", config}},
               true);
  else
    fmt::print("p_c = {:.1f} px (sd {:.2f} px over {} frames){}\n", mean, sd, xs.size(),
               write ? " -> camera.centre_column_px in " + config : "");
}

}  // namespace

void register_camera(CLI::App& root) {
  auto* cam = root.add_subcommand("camera", "Camera bring-up: list, formats, capture, See3CAM info, p_c calibration");
  cam->require_subcommand(1);

  auto list_json = std::make_shared<bool>(false);
  auto* list = cam->add_subcommand("list", "V4L2 capture devices");
  list->add_flag("--json", *list_json, "JSON output");
  list->callback([list_json] { cmd_list(*list_json); });

  auto fo = std::make_shared<CommonOptions>();
  auto* formats = cam->add_subcommand("formats", "Every format x size x frame rate the camera enumerates");
  formats->add_option("--device", fo->device, "V4L2 node")->capture_default_str();
  formats->add_flag("--json", fo->json, "JSON output");
  formats->callback([fo] { cmd_formats(fo->device, fo->json); });

  auto co = std::make_shared<CommonOptions>();
  auto count = std::make_shared<int>(10);
  auto out = std::make_shared<std::string>();
  auto* capture = cam->add_subcommand("capture", "Write N frames as PNG with their timestamps");
  add_common(capture, *co);
  capture->add_option("--count", *count, "Frames to write")->check(CLI::Range(1, 100000))->capture_default_str();
  capture->add_option("--out", *out, "Output directory")->required();
  capture->callback([co, count, out] { cmd_capture(*co, *count, *out); });

  auto info_json = std::make_shared<bool>(false);
  auto* info = cam->add_subcommand("info", "See3CAM firmware version and unique id over HID");
  info->add_flag("--json", *info_json, "JSON output");
  info->callback([info_json] { cmd_info(*info_json); });

  auto ko = std::make_shared<CommonOptions>();
  struct Calib {
    std::string image, config;
    int frames = 30;
    bool write = false;
  };
  auto k = std::make_shared<Calib>();
  auto* calib = cam->add_subcommand("calibrate-centre",
                                    "Find p_c (thesis §3.4.1): landmark stationary, laser spot on it");
  add_common(calib, *ko);
  calib->add_option("--image", k->image, "Use a still image instead of the camera")->check(CLI::ExistingFile);
  calib->add_option("--frames", k->frames, "Frames to average")->check(CLI::Range(1, 10000))->capture_default_str();
  calib->add_option("--config", k->config, "Unit config (landmark colours; p_c is written here)");
  calib->add_flag("--write", k->write, "Write camera.centre_column_px into --config");
  calib->callback([ko, k] { cmd_calibrate_centre(*ko, k->image, k->frames, k->config, k->write); });
}

}  // namespace swarmloc::app
