#include "swarmloc/vision/opencv_baseline.hpp"

#include <algorithm>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <string>

namespace swarmloc::vision {

void OpenCvBaselineDetector::mask(const HsvRange& r, cv::Mat& out) {
  if (r.h_min <= r.h_max) {
    cv::inRange(hsv_, cv::Scalar(r.h_min, r.s_min, r.v_min), cv::Scalar(r.h_max, r.s_max, r.v_max),
                out);
    return;
  }
  // hue range wrapping across 179 -> 0 (red): two boxes
  cv::inRange(hsv_, cv::Scalar(0, r.s_min, r.v_min), cv::Scalar(r.h_max, r.s_max, r.v_max), out);
  cv::inRange(hsv_, cv::Scalar(r.h_min, r.s_min, r.v_min), cv::Scalar(179, r.s_max, r.v_max), tmp_);
  cv::bitwise_or(out, tmp_, out);
}

hal::Result<Detection> OpenCvBaselineDetector::detect(const ImageView& image,
                                                      hal::TimePoint timestamp) {
  if (image.data == nullptr || image.width <= 0 || image.height <= 0)
    return hal::make_error(hal::ErrorKind::invalid_argument, "opencv baseline: empty image");
  auto* data = const_cast<std::uint8_t*>(image.data);  // cv::Mat header only; never written
  switch (image.format) {
    case PixelFormat::bgr24:
      cv::cvtColor(
          cv::Mat(image.height, image.width, CV_8UC3, data, static_cast<std::size_t>(image.stride)),
          hsv_, cv::COLOR_BGR2HSV);
      break;
    case PixelFormat::yuyv:
    case PixelFormat::uyvy:
      cv::cvtColor(
          cv::Mat(image.height, image.width, CV_8UC2, data, static_cast<std::size_t>(image.stride)),
          bgr_,
          image.format == PixelFormat::yuyv ? cv::COLOR_YUV2BGR_YUYV : cv::COLOR_YUV2BGR_UYVY);
      cv::cvtColor(bgr_, hsv_, cv::COLOR_BGR2HSV);
      break;
    default:
      return hal::make_error(
          hal::ErrorKind::unsupported,
          "opencv baseline: cannot read " + std::string(hal::to_string(image.format)) + " frames");
  }
  mask(config_.colours.upper, upper_);
  mask(config_.colours.lower, lower_);
  // findContours + moments rather than connectedComponentsWithStats: the same blobs, but ~0.3 ms
  // instead of ~40 ms on a noisy 1080p mask with OpenCV 4.6 (measured on the project machine).
  const auto blobs = [this](cv::Mat& m, std::vector<Blob>& out) {
    cv::findContours(m, contours_, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    out.clear();
    for (const auto& c : contours_) {
      const cv::Moments mo = cv::moments(c);
      if (mo.m00 < config_.min_section_area_px) continue;
      out.push_back({cv::boundingRect(c), mo.m00, mo.m10 / mo.m00, mo.m01 / mo.m00});
    }
  };
  blobs(upper_, upper_blobs_);
  blobs(lower_, lower_blobs_);

  Detection best;
  best.timestamp = timestamp;
  double best_area = 0;
  for (const Blob& u : upper_blobs_) {
    for (const Blob& l : lower_blobs_) {
      if (u.area + l.area <= best_area) continue;
      const int overlap =
          std::min(u.box.x + u.box.width, l.box.x + l.box.width) - std::max(u.box.x, l.box.x);
      if (overlap < config_.min_overlap_ratio * std::min(u.box.width, l.box.width)) continue;
      const int gap = l.box.y - (u.box.y + u.box.height);
      if (gap < -1 || gap > std::max(2.0, config_.max_gap_ratio * u.box.height)) continue;
      best_area = u.area + l.area;
      best.detected = true;
      best.support = static_cast<int>(best_area);
      best.x = (u.cx * u.area + l.cx * l.area) / best_area;
      best.y = 0.5 * ((u.box.y + u.box.height - 1) + l.box.y);  // last upper / first lower row
      best.size_px = l.cy - u.cy;
      best.spread_px = 0.0;
    }
  }
  return best;
}

}  // namespace swarmloc::vision
