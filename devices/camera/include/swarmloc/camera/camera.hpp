// Camera setup on top of a hal::VideoSource (V4L2 or mock): pick a mode from what the device
// enumerates, lock exposure and white balance so the detector's colour model stays valid,
// decode frames to BGR when the detector cannot sample them directly (MJPEG), and stamp
// frames at mid-exposure (uvcvideo stamps the start of exposure).
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/hal/video.hpp"

namespace swarmloc::camera {

struct ModeRequest {
  std::uint32_t width = 1920;  // thesis §3.2.1: 1920x1080 at ~30 fps
  std::uint32_t height = 1080;
  double fps = 30.0;
  // Uncompressed first: the detector samples UYVY/YUYV directly; MJPEG costs ~5 ms to decode.
  std::vector<hal::PixelFormat> formats = default_formats();  // UYVY, YUYV, MJPEG
  static std::vector<hal::PixelFormat> default_formats();
};

// The enumerated mode closest to the request: exact size preferred, then format order, then the
// interval nearest to the requested rate. not_found if no mode has a usable format.
hal::Result<hal::VideoConfig> choose_mode(const std::vector<hal::VideoMode>& modes,
                                          const ModeRequest& request);

struct ColourLock {
  std::int32_t exposure_100us = 150;  // 15 ms: below a 30 fps frame time
  std::int32_t white_balance_k = 4600;
};
// Manual exposure and white balance with the given values, read back to confirm.
hal::Status lock_colour_controls(hal::VideoSource& source, const ColourLock& lock);

// Start-of-exposure timestamp + half the exposure: the instant the image represents, the one
// to read the encoder and LiDAR buffers at.
hal::TimePoint mid_exposure(hal::TimePoint start_of_exposure, std::int32_t exposure_100us);

// The image's mid-exposure instant from the driver's stamp. With a calibrated offset
// (unit.yaml camera.latency_ms, measured by `swarmloc camera latency`) it is stamp − latency,
// whatever the driver claims. Without one, the driver's timestamp-source flag is taken at its
// word: start of exposure + exposure/2, or end of frame − exposure/2. For uvcvideo that word is
// wrong by the camera's readout/USB latency plus half the exposure (docs/bringup-camera.md).
hal::TimePoint image_time(const hal::FrameView& frame, hal::Duration exposure,
                          std::optional<hal::Duration> calibrated_latency);

// Converts any frame to BGR (MJPEG decoded with OpenCV); `out` is reused between calls.
hal::Status decode_to_bgr(const hal::FrameView& frame, cv::Mat& out);

// Reads an image file (PNG, JPEG, ...) as BGR; not_found / invalid_argument naming the file.
hal::Result<cv::Mat> load_image_bgr(const std::string& path);

}  // namespace swarmloc::camera
