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
      cv::cvtColor(cv::Mat(image.height, image.width, CV_8UC3, data,
                           static_cast<std::size_t>(image.stride)),
                   hsv_, cv::COLOR_BGR2HSV);
      break;
    case PixelFormat::yuyv:
    case PixelFormat::uyvy:
      cv::cvtColor(cv::Mat(image.height, image.width, CV_8UC2, data,
                           static_cast<std::size_t>(image.stride)),
                   bgr_,
                   image.format == PixelFormat::yuyv ? cv::COLOR_YUV2BGR_YUYV
                                                     : cv::COLOR_YUV2BGR_UYVY);
      cv::cvtColor(bgr_, hsv_, cv::COLOR_BGR2HSV);
      break;
    default:
      return hal::make_error(hal::ErrorKind::unsupported,
                             "opencv baseline: cannot read " +
                                 std::string(hal::to_string(image.format)) + " frames");
  }
  mask(config_.colours.upper, upper_);
  mask(config_.colours.lower, lower_);
  const int nu = cv::connectedComponentsWithStats(upper_, labels_u_, stats_u_, cent_u_, 8, CV_32S);
  const int nl = cv::connectedComponentsWithStats(lower_, labels_l_, stats_l_, cent_l_, 8, CV_32S);

  Detection best;
  best.timestamp = timestamp;
  int best_area = 0;
  for (int u = 1; u < nu; ++u) {  // label 0 is the background
    const int ua = stats_u_.at<int>(u, cv::CC_STAT_AREA);
    if (ua < config_.min_section_area_px) continue;
    const int ux = stats_u_.at<int>(u, cv::CC_STAT_LEFT), uw = stats_u_.at<int>(u, cv::CC_STAT_WIDTH);
    const int uy = stats_u_.at<int>(u, cv::CC_STAT_TOP), uh = stats_u_.at<int>(u, cv::CC_STAT_HEIGHT);
    for (int l = 1; l < nl; ++l) {
      const int la = stats_l_.at<int>(l, cv::CC_STAT_AREA);
      if (la < config_.min_section_area_px || ua + la <= best_area) continue;
      const int lx = stats_l_.at<int>(l, cv::CC_STAT_LEFT), lw = stats_l_.at<int>(l, cv::CC_STAT_WIDTH);
      const int ly = stats_l_.at<int>(l, cv::CC_STAT_TOP);
      const int overlap = std::min(ux + uw, lx + lw) - std::max(ux, lx);
      if (overlap < config_.min_overlap_ratio * std::min(uw, lw)) continue;
      const int gap = ly - (uy + uh);
      if (gap < -1 || gap > std::max(2.0, config_.max_gap_ratio * uh)) continue;
      best_area = ua + la;
      best.detected = true;
      best.support = ua + la;
      best.x = (cent_u_.at<double>(u, 0) * ua + cent_l_.at<double>(l, 0) * la) / (ua + la);
      best.y = 0.5 * ((uy + uh - 1) + ly);  // between the last upper and the first lower row
      best.size_px = cent_l_.at<double>(l, 1) - cent_u_.at<double>(u, 1);
      best.spread_px = 0.0;
    }
  }
  return best;
}

}  // namespace swarmloc::vision
