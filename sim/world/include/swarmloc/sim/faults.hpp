// Fault schedules: what goes wrong, on which unit's device, at which simulated time.
// They come from a scenario's `faults:` list or from a file given to `swarmloc sim --faults`
// (a YAML map with one `faults:` list); the harness (sim/harness, fault_injector.hpp) applies
// them to the simulated devices and watches the unit recover. Syntax: docs/simulator.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::sim {

enum class FaultDevice : std::uint8_t { dynamixel, lidar, camera, process };
std::string_view to_string(FaultDevice d) noexcept;

enum class FaultType : std::uint8_t {
  // dynamixel: the next `count` status packets are ...
  dxl_drop,            // not sent
  dxl_corrupt,         // sent with one byte flipped (CRC fails)
  dxl_corrupt_length,  // sent with a damaged LEN field
  dxl_garbage,         // preceded by junk including a false header
  dxl_late,            // sent `delay_ms` late
  dxl_overload,        // Hardware Error Status: overload (a Shutdown bit: torque off, alert set)
  dxl_overheat,        // Hardware Error Status: overheating (also a Shutdown bit)
  // lidar
  lidar_hang,        // stops answering until power-cycled
  lidar_nack_every,  // every `every`-th transaction NACKed, for `duration_s`
  lidar_stuck_busy,  // the busy bit never clears until reset or power cycle
  // camera
  camera_drop,         // the next `count` frames never reach the host
  camera_unplug,       // the device disappears for `duration_s`, then comes back
  camera_queue_error,  // the capture queue goes into error (VIDIOC_DQBUF: EIO), the frames in
                       // flight are lost; the V4L2 source restarts streaming in place
  camera_stall,        // frames stop without an unplug (uvcvideo after a USB transfer error:
                       // no URB resubmitted) until the device is closed and opened again
  // process
  process_restart,  // the unit's runtime is destroyed and a new one started (new epoch)
};
// The `kind:` spelling ("corrupt-length", "nack-every", ...).
std::string_view kind_name(FaultType t) noexcept;
FaultDevice device_of(FaultType t) noexcept;

struct FaultSpec {
  double at_s = 0;  // simulated seconds since the world started
  std::string unit;
  FaultType type = FaultType::dxl_drop;
  int count = 1;          // dynamixel replies / camera frames affected
  double duration_s = 0;  // camera unplug, LiDAR NACK storm
  double delay_ms = 0;    // dynamixel late replies
  int every = 2;          // LiDAR nack-every
  // Where it was written, for errors found later (an unknown unit): "file: faults[3]".
  std::string origin;
};

// A YAML text holding a map with a `faults:` list (the `--faults FILE` format).
hal::Result<std::vector<FaultSpec>> parse_faults(std::string_view yaml_text,
                                                 const std::filesystem::path& name_for_errors);
hal::Result<std::vector<FaultSpec>> load_faults(const std::filesystem::path& file);
// A fault naming a unit not in `unit_ids` is an error naming its origin and the `unit` key.
hal::Status check_fault_units(const std::vector<FaultSpec>& faults,
                              const std::vector<std::string>& unit_ids);

}  // namespace swarmloc::sim
