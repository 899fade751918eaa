// unit.yaml: everything one sensor unit's runtime needs. The same file format runs
// a unit on a Jetson with real devices and in `swarmloc sim`: the endpoint strings select the
// backends at run time:
//
//   unit: S1
//   swarm: lab
//   transport: {kind: mqtt, host: 127.0.0.1, port: 1883}     # or in_process (sim only)
//              # connect_timeout_s: 30 (give up without a first connection after; 0 = never)
//              # broker security (docs/security.md): username: S1, password_file: secrets/S1,
//              # ca_file: ca.crt, [cert_file, key_file, tls_version, verify_hostname]
//   servo:  {endpoint: "serial:/dev/swarmloc/dxl?baud=1000000", id: 1, zero_step: 2037}
//   lidar:  {endpoint: "i2c:/dev/i2c-1", rate_hz: 20, require_schedule: true,
//            address: 0x62,   # 7-bit, even; another is programmed by serial number at start
//            model: {k: 0.1007, b: 2.6578, sigma_cm: [[500, 4], [1000, 2], ...]},
//            power_en: {chip: gpiochip0, line: 17, active_low: false, start: on}}   # optional
//            # start: the level POWER_EN is requested at: on (default: unit powered), off
//            # (unpowered until the driver powers it) or as_is (the line keeps what it has)
//   camera: {endpoint: "v4l2:/dev/video0", width: 1920, height: 1080, exposure_ms: 10,
//            latency_ms: 30.2,   # driver stamp − mid-exposure, from `swarmloc camera latency`;
//            # absent: the driver's timestamp-source flag is believed (SOE: stamp + exposure/2),
//            # which for uvcvideo is an exposure plus the camera's latency late (bringup-camera.md)
//            reopen_after_timeouts: 5,  # timeouts in a row before a camera is reopened; 0: never
//            hfov_deg: 60.2, centre_column_px: 959.5,  # p_c, `swarmloc camera calibrate-centre`
//            image_width: 1920}  # the frame width p_c was measured on: must be camera.width
//   detector: {rate_hz: 10, acquire_iterations: 3, particles: 4000}   # and every setting of
//             # vision::ParticleDetectorConfig: seed, min_support, detect_spread_px, ...
//   landmark: {upper: {hue: [45, 80], saturation: [90, 255], value: [50, 255]},
//              lower: {hue: [170, 8]}}   # optional: the landmark `swarmloc detect` and
//             # `camera calibrate-centre` look for without --target (default: the first target's)
//   angle_sigma_rad: [[1000, 0.002], [8000, 0.003]]
//   # or, instead of lidar.model and angle_sigma_rad (and the default for servo.zero_step):
//   characterization: thesis-S1   # thesis-S1, thesis-S2 (configs/sensors/, built in) or a file
//                                 # of the same keys, relative to this one
//   measure: {readings_per_target: 10, lock_frames: 3, lock_error_rad: 0.004, target_timeout_s: 30}
//   targets:
//     - {id: S2, upper: {hue: [84, 96]}, lower: {hue: [149, 161]}, radius_mm: 53}
//   sim: {scenario: fig-3.1, seed: 1}   # the world of sim: endpoints (all three); without it
//                                       # each sim: device stands alone (hardware.hpp)
//   time: {source: in_band, period_s: 2, warmup_period_s: 0.5, fast_period_s: 0.1,
//          stale_after_s: 60, min_samples: 8}
//         # or {source: system, max_error_ms: 50} (swarm_time.hpp, docs/runtime.md "Time")
//
// Every error names the file, the line and the key ("unit.yaml:5: lidar.model.k: expected a
// number, got 'fast'"); unknown keys are refused (swarmloc/config/yaml_reader.hpp).
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/control/servo_controller.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/sensing/interpolated_table.hpp"
#include "swarmloc/sensing/lidar_model.hpp"
#include "swarmloc/timesync/swarm_time.hpp"
#include "swarmloc/transport/config.hpp"
#include "swarmloc/vision/particle_detector.hpp"

namespace swarmloc::runtime {

// Which backend an endpoint string selects (hardware.hpp opens each; sim: the simulator's).
enum class EndpointScheme : std::uint8_t { serial, i2c, mcp2221, v4l2, sim };
inline constexpr config::Name<EndpointScheme> kEndpointSchemes[] = {
    {"serial", EndpointScheme::serial},
    {"i2c", EndpointScheme::i2c},
    {"mcp2221", EndpointScheme::mcp2221},
    {"v4l2", EndpointScheme::v4l2},
    {"sim", EndpointScheme::sim}};
std::string_view to_string(EndpointScheme scheme) noexcept;

// "serial:/dev/swarmloc/dxl?baud=1000000" -> {scheme serial, path /dev/swarmloc/dxl, {baud:
// 1000000}}
struct Endpoint {
  EndpointScheme scheme = EndpointScheme::sim;
  std::string path;
  std::map<std::string, std::string> params;
  [[nodiscard]] std::string str() const;
};
// Known schemes only; `what` names the config key in errors.
hal::Result<Endpoint> parse_endpoint(std::string_view text, std::string_view what);

// A GPIO line given as {chip: gpiochip0, line: 17, active_low: false}: the LIDAR-Lite's POWER_EN
// (the driver power-cycles a locked-up unit through it, manual "POWER_EN").
// on / off: requested as an output at the active / inactive logical level; as_is: requested
// with the direction and level the line already has (a previous run's, or its pull's).
enum class GpioStartLevel : std::uint8_t { as_is, on, off };

struct GpioLineConfig {
  std::string chip;   // anything gpiod_chip_open_lookup takes: gpiochip0, /dev/gpiochip0, a label
  unsigned line = 0;  // offset on that chip
  bool active_low = false;
  // The logical level the line is requested at (lidar.power_en.start), so opening never lets
  // it fall to its pull. POWER_EN: `on` (unit powered), the level the driver sets first anyway.
  GpioStartLevel start = GpioStartLevel::on;
};

struct TargetConfig {
  std::string id;
  vision::LandmarkColours colours;
  bool colours_given = false;  // false: a simulator may take them from its world's landmark
  double radius_mm = sensing::kLandmarkRadiusMm;
};

struct UnitConfig {
  std::string unit;
  std::string swarm = "default";
  std::filesystem::path source;          // file it came from ("" when built in code)
  transport::TransportConfig transport;  // transport/config.hpp, shared with base.yaml

  Endpoint servo_endpoint{EndpointScheme::sim, "", {}};
  int servo_id = 1;
  int zero_step = 2048;                      // encoder step at 0 rad (thesis: 2037 S1, 2052 S2)
  std::uint32_t servo_profile_velocity = 0;  // 0.229 rpm units, 0 = as fast as it can

  Endpoint lidar_endpoint{EndpointScheme::sim, "", {}};
  double lidar_rate_hz = 20.0;   // thesis §3.2.2
  bool require_schedule = true;  // fire only inside the base station's slots
  // f⁻¹ and σ table (§3.4.2.1), `lidar.model`; none: not characterized (a simulated unit
  // takes its world's, real hardware the default model, lidar_model_or_default()).
  std::optional<sensing::LidarModel> lidar_model;
  std::optional<GpioLineConfig> lidar_power_en;  // real hardware only; none: reset command instead
  std::uint8_t lidar_address = 0x62;             // lidar.address (manual: 0x62 unless re-addressed)

  Endpoint camera_endpoint{EndpointScheme::sim, "", {}};
  std::uint32_t camera_width = 1920, camera_height = 1080;
  double exposure_ms = 10.0;  // the image belongs to its mid-exposure instant (§3.3.1)
  // Calibrated driver stamp − mid-exposure (camera.latency_ms): t_image = stamp − latency.
  std::optional<double> camera_latency_ms;
  int camera_reopen_after_timeouts = 5;  // camera.reopen_after_timeouts (CameraSession); 0: never
  // camera.image_width: the width of the frames camera.centre_column_px was measured on
  // (written with it by `camera calibrate-centre --write`); a p_c is a column of that width.
  std::optional<std::uint32_t> camera_image_width;

  double encoder_rate_hz = 100.0;           // XL430 feedback rate used in the thesis
  double detector_rate_hz = 10.0;           // thesis: detector at 10 Hz
  int acquire_iterations = 3;               // detector passes per frame until locked (the thesis
                                            // iterates on the last image while no new one arrived)
  vision::ParticleDetectorConfig detector;  // `detector:` (colours: per target, below)
  // `landmark:`: the colours the bring-up tools look for without --target (none: the first
  // target's); the runtime itself looks for each target's.
  std::optional<vision::LandmarkColours> landmark;
  control::ControllerConfig controller;

  sensing::InterpolatedTable angle_sigma_rad{0.002};  // σθ over distance (§3.4.2.2)

  int readings_per_target = 10;    // K (§5.1.1: 10 per position)
  int lock_frames = 3;             // consecutive centred detections before measuring
  double lock_error_rad = 0.004;   // "centred": |bearing from p_c| below this
  double target_timeout_s = 30.0;  // give up on a target not found in this time
  std::vector<TargetConfig> targets;

  timesync::TimeSyncConfig time;  // how this unit tells swarm time

  // sim: endpoints in `swarmloc unit` simulate this scenario's world for this unit (all three
  // sim:); empty: each sim: device stands alone on the bench (runtime::simulation_of).
  std::string sim_scenario;
  std::uint64_t sim_seed = 1;

  [[nodiscard]] const sensing::LidarModel& lidar_model_or_default() const;
  [[nodiscard]] hal::Status validate() const;
};

hal::Result<UnitConfig> parse_unit_config(std::string_view yaml_text, std::string_view source);
hal::Result<UnitConfig> load_unit_config(const std::filesystem::path& file);

}  // namespace swarmloc::runtime
