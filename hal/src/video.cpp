#include "swarmloc/hal/video.hpp"

namespace swarmloc::hal {

std::string_view to_string(PixelFormat f) noexcept {
  switch (f) {
    case PixelFormat::yuyv:
      return "YUYV";
    case PixelFormat::uyvy:
      return "UYVY";
    case PixelFormat::mjpeg:
      return "MJPG";
    case PixelFormat::bgr24:
      return "BGR3";
    case PixelFormat::gray8:
      return "GREY";
  }
  return "?";
}

std::string_view to_string(TimestampSource s) noexcept {
  switch (s) {
    case TimestampSource::start_of_exposure:
      return "start-of-exposure";
    case TimestampSource::end_of_frame:
      return "end-of-frame";
  }
  return "?";
}

}  // namespace swarmloc::hal
