// `--config unit.yaml` for the bring-up tools (`dxl`, `lidar`, `camera`, `detect`): the unit's
// own file, read by the unit's own loader (runtime::load_unit_config), so a file a tool accepts
// is one `swarmloc unit` accepts, and the device settings in it are never typed twice. An
// option given on the command line wins over the config (given()).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/runtime/config.hpp"

namespace swarmloc::app {

// `path` through the unit loader, or the command ends: its "file:line: key: why" printed as
// every error is (print_error), exit 2.
runtime::UnitConfig load_unit_or_exit(std::string_view command, const std::string& path, bool json);

// True when option `name` (e.g. "--baud") of `app` was given on the command line (false for
// an option `app` does not have).
bool given(const CLI::App& app, std::string_view name);

// "; default with --config: <key>": the help text of an option that a config key sets.
std::string config_default(std::string_view key);

// servo: as `dxl` takes it. serial:PATH?baud=N&latency_ms=M -> PATH, N, M; sim: -> the
// in-process simulator with the unit's servo ID ("sim:<servo.id>").
struct ServoSettings {
  std::string port;
  std::uint32_t baud = 57600;
  std::optional<int> latency_ms;
  int id = 1;
  int zero_step = 2048;
};
hal::Result<ServoSettings> servo_settings(const runtime::UnitConfig& config);

// lidar: as `lidar` takes it. i2c:PATH -> --bus PATH; mcp2221:[SERIAL] -> --mcp2221 [SERIAL];
// sim: -> --sim; lidar.address; lidar.power_en -> --power-gpio CHIP:LINE (+ active_low).
struct LidarSettings {
  std::string bus;
  std::optional<std::string> mcp2221;
  bool sim = false;
  std::uint8_t address = 0x62;
  std::optional<runtime::GpioLineConfig> power_en;
};
hal::Result<LidarSettings> lidar_settings(const runtime::UnitConfig& config);

// camera: as the camera tools take it. v4l2:PATH -> --device PATH (sim: is passed on as
// "sim:"), camera.width/height, camera.exposure_ms in V4L2's 100 µs units (--exposure).
struct CameraSettings {
  std::string device;
  std::uint32_t width = 1920, height = 1080;
  std::int32_t exposure_100us = 100;
};
CameraSettings camera_settings(const runtime::UnitConfig& config);

// The landmark a bring-up tool (`detect`, `camera calibrate-centre`) looks for: the colours of
// target `target` of the config, else (no target named) of its landmark: section, else of its
// first target. `from` names them for the output: "target S2", "landmark:". A target whose
// colours are not given (a sim: unit takes them from its world) is an error naming it.
struct ToolLandmark {
  vision::LandmarkColours colours;
  std::string from;
};
hal::Result<ToolLandmark> landmark_to_look_for(const runtime::UnitConfig& config,
                                               std::string_view target);

// "hue [45, 80], saturation [90, 255], value [50, 255]"
std::string describe(const vision::HsvRange& r);

}  // namespace swarmloc::app
