// The bench: the scene a stand-alone simulated device sees when no scenario's world is
// simulated (a `sim:` endpoint without `sim.scenario`, beside real devices or alone, and the
// camera tools' `--device sim:`; docs/runtime.md "Simulated devices"). The unit stands at the
// origin facing +x; one landmark stands kBenchRangeMm in front of it in a 6 m x 4 m room, and
// nothing moves. What each twin gives:
//   servo   the XL430-W250 twin (model 1060), answering as servo.id at 1 Mbaud; it starts at
//           servo.zero_step (head 0 rad) and the simulated camera and LiDAR turn with it.
//   lidar   the LIDAR-Lite v3 twin with the unit's LiDAR model, its beam cast into the bench:
//           the landmark's near face (2000 - 53 mm) with the head at 0, the wall elsewhere.
//   camera  the camera twin (UYVY, camera.width x camera.height, 30 fps): the landmark, its
//           centre on the middle column with the head at 0.
// The landmark is the first target (its id and colours; colours not given: the detector's
// defaults, green over red, which the unit then looks for), or for the camera tools one in the
// colours the tool looks for.
// A real servo does not turn the simulated head: beside one, the simulated camera and LiDAR
// keep looking straight at the landmark.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "swarmloc/harness/sim_devices.hpp"
#include "swarmloc/runtime/config.hpp"
#include "swarmloc/sim/world.hpp"
#include "swarmloc/vision/detector.hpp"

namespace swarmloc::harness {

inline constexpr double kBenchRangeMm = 2000.0;         // unit centre to landmark centre
inline constexpr const char* kBenchLandmark = "bench";  // the landmark's id without a target

// A look the detector finds with these colours (the inverse of colour_range: the middle hue of
// each range, saturation and value well inside it).
sim::LandmarkLook look_for(const vision::LandmarkColours& colours);

class BenchDevices {
 public:
  // The bench of `config`: its unit, first target, camera size, servo id and zero step, LiDAR
  // model; the devices keep time on `clock`.
  static hal::Result<std::unique_ptr<BenchDevices>> create(const runtime::UnitConfig& config,
                                                           hal::Clock& clock);
  // For the camera tools: a landmark in `colours` before a width x height camera.
  static hal::Result<std::unique_ptr<BenchDevices>> for_camera(
      const vision::LandmarkColours& colours, std::uint32_t width, std::uint32_t height,
      hal::Clock& clock);
  BenchDevices(const BenchDevices&) = delete;
  BenchDevices& operator=(const BenchDevices&) = delete;

  [[nodiscard]] SimUnitDevices& devices() { return *devices_; }
  [[nodiscard]] sim::World& world() { return world_; }
  // What the bench is, for messages: "bench: landmark S2 at 2000 mm straight ahead".
  [[nodiscard]] std::string describe() const;

 private:
  explicit BenchDevices(sim::World world) : world_(std::move(world)) {}
  static hal::Result<std::unique_ptr<BenchDevices>> build(const std::string& unit,
                                                          const runtime::UnitConfig& config,
                                                          const std::string& landmark,
                                                          const sim::LandmarkLook& look,
                                                          hal::Clock& clock);
  sim::World world_;
  std::unique_ptr<SimUnitDevices> devices_;
  std::string landmark_;
};

}  // namespace swarmloc::harness
