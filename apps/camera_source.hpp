// The camera tools' video source (`camera capture | formats | calibrate-centre`, `detect`):
// `--device /dev/videoN` a V4L2 node, `--device sim:` the simulated camera on the bench
// (harness/bench.hpp): the camera twin (UYVY, 30 fps, one mode of the requested size) looking
// at one landmark 2 m ahead, its centre on the middle column, in the colours the tool looks
// for, so a tool finds it. The spelling is the one of `dxl --port sim:` and of unit.yaml's
// `sim:` endpoints.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "swarmloc/camera/camera_session.hpp"
#include "swarmloc/vision/detector.hpp"

namespace swarmloc::app {

inline constexpr std::string_view kSimCamera = "sim:";
[[nodiscard]] bool is_sim_camera(std::string_view device);

// Opens `device` on each call (the session reopens through it after an unplug). For sim: the
// bench is made once per factory and shows `colours` before a width x height camera; anything
// after "sim:" is refused when the factory is called.
camera::VideoFactory camera_factory(const std::string& device,
                                    const vision::LandmarkColours& colours = {},
                                    std::uint32_t width = 1920, std::uint32_t height = 1080);

}  // namespace swarmloc::app
