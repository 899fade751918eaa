#include "swarmloc/camera/camera.hpp"

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace swarmloc::camera {

std::vector<hal::PixelFormat> ModeRequest::default_formats() {
  return {hal::PixelFormat::uyvy, hal::PixelFormat::yuyv, hal::PixelFormat::mjpeg};
}

hal::Result<hal::VideoConfig> choose_mode(const std::vector<hal::VideoMode>& modes,
                                          const ModeRequest& req) {
  const hal::VideoMode* best = nullptr;
  std::tuple<int, std::size_t, std::uint64_t> best_key{};
  for (const auto& m : modes) {
    const auto fit = std::find(req.formats.begin(), req.formats.end(), m.format);
    if (fit == req.formats.end() || m.intervals.empty()) continue;
    const std::uint64_t area_diff =
        static_cast<std::uint64_t>(std::llabs(static_cast<long long>(m.width) * m.height -
                                              static_cast<long long>(req.width) * req.height));
    const int exact = (m.width == req.width && m.height == req.height) ? 0 : 1;
    const std::tuple key{exact, static_cast<std::size_t>(fit - req.formats.begin()), area_diff};
    if (!best || key < best_key) {
      best = &m;
      best_key = key;
    }
  }
  if (!best)
    return hal::make_error(hal::ErrorKind::not_found,
                           "camera: no mode in a usable format (UYVY, YUYV, MJPEG)");
  hal::VideoConfig c;
  c.format = best->format;
  c.width = best->width;
  c.height = best->height;
  c.interval = best->intervals.front();
  for (const auto& i : best->intervals)
    if (std::abs(i.fps() - req.fps) < std::abs(c.interval.fps() - req.fps)) c.interval = i;
  return c;
}

hal::Status lock_colour_controls(hal::VideoSource& source, const ColourLock& lock) {
  using hal::VideoControl;
  // order matters on UVC: the manual values are only writable once auto is off
  SWARMLOC_TRY(source.set_control(VideoControl::auto_exposure, 0));
  SWARMLOC_TRY(source.set_control(VideoControl::exposure_absolute, lock.exposure_100us));
  SWARMLOC_TRY(source.set_control(VideoControl::auto_white_balance, 0));
  SWARMLOC_TRY(source.set_control(VideoControl::white_balance_temperature, lock.white_balance_k));
  // A driver may clamp or round a value without an error: read both back.
  SWARMLOC_TRY_ASSIGN(auto e, source.get_control(VideoControl::exposure_absolute));
  if (e != lock.exposure_100us)
    return hal::make_error(hal::ErrorKind::protocol, "camera: exposure reads back " +
                                                         std::to_string(e) + " after setting " +
                                                         std::to_string(lock.exposure_100us));
  SWARMLOC_TRY_ASSIGN(auto wb, source.get_control(VideoControl::white_balance_temperature));
  if (wb != lock.white_balance_k)
    return hal::make_error(hal::ErrorKind::protocol,
                           "camera: white balance reads back " + std::to_string(wb) +
                               " K after setting " + std::to_string(lock.white_balance_k) + " K");
  return {};
}

hal::TimePoint mid_exposure(hal::TimePoint soe, std::int32_t exposure_100us) {
  return soe + std::chrono::microseconds(50LL * exposure_100us);
}

hal::TimePoint image_time(const hal::FrameView& frame, hal::Duration exposure,
                          std::optional<hal::Duration> calibrated_latency) {
  if (calibrated_latency) return frame.timestamp - *calibrated_latency;
  return frame.timestamp_source == hal::TimestampSource::start_of_exposure
             ? frame.timestamp + exposure / 2
             : frame.timestamp - exposure / 2;
}

hal::Status decode_to_bgr(const hal::FrameView& f, cv::Mat& out) {
  auto* p = const_cast<std::uint8_t*>(f.data.data());  // header only, never written
  const auto h = static_cast<int>(f.height), w = static_cast<int>(f.width);
  // Only f.data is this frame: rows past it would be an older frame's, never decode them.
  if (f.format != hal::PixelFormat::mjpeg) {
    const std::size_t bpp = f.format == hal::PixelFormat::bgr24   ? 3
                            : f.format == hal::PixelFormat::gray8 ? 1
                                                                  : 2;
    const std::size_t need =
        f.height == 0 ? 0 : std::size_t{f.stride} * (f.height - 1) + bpp * f.width;
    if (f.data.size() < need || f.stride < bpp * f.width)
      return hal::make_error(hal::ErrorKind::protocol, "camera: short frame " +
                                                           std::to_string(f.sequence) + ": " +
                                                           std::to_string(f.data.size()) + " of " +
                                                           std::to_string(need) + " bytes");
  }
  switch (f.format) {
    case hal::PixelFormat::mjpeg: {
      const cv::Mat raw(1, static_cast<int>(f.data.size()), CV_8UC1, p);
      out = cv::imdecode(raw, cv::IMREAD_COLOR);
      if (out.empty())
        return hal::make_error(hal::ErrorKind::protocol,
                               "camera: corrupt MJPEG frame " + std::to_string(f.sequence));
      return {};
    }
    case hal::PixelFormat::uyvy:
    case hal::PixelFormat::yuyv:
      cv::cvtColor(
          cv::Mat(h, w, CV_8UC2, p, f.stride), out,
          f.format == hal::PixelFormat::uyvy ? cv::COLOR_YUV2BGR_UYVY : cv::COLOR_YUV2BGR_YUYV);
      return {};
    case hal::PixelFormat::bgr24:
      cv::Mat(h, w, CV_8UC3, p, f.stride).copyTo(out);
      return {};
    case hal::PixelFormat::gray8:
      cv::cvtColor(cv::Mat(h, w, CV_8UC1, p, f.stride), out, cv::COLOR_GRAY2BGR);
      return {};
  }
  return hal::make_error(hal::ErrorKind::unsupported, "camera: unknown pixel format");
}

hal::Result<cv::Mat> load_image_bgr(const std::string& path) {
  if (!std::filesystem::exists(path))
    return hal::make_error(hal::ErrorKind::not_found, "image file " + path + " does not exist");
  cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
  if (m.empty())
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "image file " + path + " could not be decoded");
  return m;
}

}  // namespace swarmloc::camera
