// The conventional full-frame detector, for comparison with the particle detector in tests and
// benchmarks: cvtColor -> HSV -> inRange per section -> contours + moments -> the largest
// upper blob sitting on a lower blob. It reads every pixel of every frame, which is what the
// sampling detector avoids.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "swarmloc/vision/detector.hpp"

namespace swarmloc::vision {

struct OpenCvBaselineConfig {
  LandmarkColours colours{};
  int min_section_area_px = 12;    // smaller blobs are noise
  double min_overlap_ratio = 0.5;  // horizontal overlap of the two sections / narrower width
  double max_gap_ratio = 0.25;     // vertical gap between sections / upper section height
};

class OpenCvBaselineDetector final : public Detector {
 public:
  explicit OpenCvBaselineDetector(OpenCvBaselineConfig config = {}) : config_(config) {}
  hal::Result<Detection> detect(const ImageView& image, hal::TimePoint timestamp) override;
  void reset() override {}
  [[nodiscard]] std::string_view name() const override { return "opencv-baseline"; }

 private:
  void mask(const HsvRange& r, cv::Mat& out);

  OpenCvBaselineConfig config_;
  // Reused between frames: OpenCV reallocates only when the frame size changes.
  cv::Mat bgr_, hsv_, upper_, lower_, tmp_;
  struct Blob {
    cv::Rect box;
    double area, cx, cy;  // contour area and centroid from its moments
  };
  std::vector<std::vector<cv::Point>> contours_;
  std::vector<Blob> upper_blobs_, lower_blobs_;
};

}  // namespace swarmloc::vision
