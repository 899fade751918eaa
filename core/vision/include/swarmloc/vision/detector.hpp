// Landmark detectors (thesis §3.3.2): find the centre of a two-colour cylinder on a frame.
#pragma once

#include <string_view>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/vision/image.hpp"

namespace swarmloc::vision {

// The landmark's colour model: the upper and the lower section (thesis Fig. 3.7: green over
// red on the implemented units).
struct LandmarkColours {
  HsvRange upper{45, 80, 90, 255, 50, 255};   // green: OpenCV hue 60
  HsvRange lower{170, 8, 110, 255, 50, 255};  // red: wraps across 179 -> 0
  [[nodiscard]] hal::Status validate() const;
};

// One detector output (thesis §3.3.2, "both the average and the variance of the position of
// all samples are estimated"). Pixel coordinates: x to the right, y down, (0,0) the centre of
// the top-left pixel.
struct Detection {
  bool detected = false;
  double x = 0.0;  // landmark centre (colour transition), px
  double y = 0.0;
  double spread_px = 0.0;  // sqrt(var_x + var_y) of the (weighted) samples
  // Apparent size, proportional to the landmark's height (0 = n/a). Particle detector: mean
  // separation 2d of the matching sample lines (about half the height); baseline: distance
  // between the two sections' centroids (half the height).
  double size_px = 0.0;
  int support = 0;             // samples (particles or pixels) that matched the colour model
  hal::TimePoint timestamp{};  // the frame's timestamp, passed through
};

class Detector {
 public:
  virtual ~Detector() = default;
  // Processes one frame (or the same frame again: the thesis iterates on the last image when
  // no new one has arrived). Errors only for an unusable image.
  virtual hal::Result<Detection> detect(const ImageView& image, hal::TimePoint timestamp) = 0;
  // Forgets everything learned from previous frames.
  virtual void reset() = 0;
  [[nodiscard]] virtual std::string_view name() const = 0;
};

}  // namespace swarmloc::vision
