// Fitting a LiDAR model from a characterization recording (thesis §3.4.2.1: many readings
// at each of several known distances against a flat panel), and plotting it like thesis
// Figs. 3.15 (readings vs truth with the fitted line) and 3.16 (σ vs distance).
#pragma once

#include <filesystem>
#include <istream>
#include <span>
#include <string>
#include <vector>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/sensing/lidar_model.hpp"

namespace swarmloc::sensing {

struct CharacterizationSample {
  double true_mm = 0;
  double reading_cm = 0;
  bool valid = true;  // false for readings the driver marked invalid
};

// CSV with a header naming the columns true_mm and reading_cm (optional: valid as 0/1);
// '#' starts a comment. Without a header the first two columns are taken in that order.
// Errors name the source and line.
[[nodiscard]] hal::Result<std::vector<CharacterizationSample>> read_characterization_csv(
    std::istream& in, std::string_view source = "csv");
[[nodiscard]] hal::Result<std::vector<CharacterizationSample>> read_characterization_csv(
    const std::filesystem::path& path);

struct DistanceStats {
  double true_mm = 0;
  std::size_t n = 0;        // valid readings
  std::size_t invalid = 0;  // dropped: marked invalid, or <= the no-return reading (1 cm)
  double mean_cm = 0;
  double sd_cm = 0;  // sample standard deviation (n − 1); 0 when n < 2
  double min_cm = 0;
  double max_cm = 0;
  double q1_cm = 0, median_cm = 0, q3_cm = 0;  // for the box plot
  double residual_cm = 0;                      // mean − f(true)
};

struct Characterization {
  LidarModel model;
  std::vector<DistanceStats> distances;  // increasing true distance
  std::size_t samples = 0;
  std::size_t invalid = 0;
  double rms_residual_cm = 0;  // over all valid readings
};

struct CharacterizeOptions {
  std::string unit;
  double landmark_radius_mm = kLandmarkRadiusMm;
  double no_return_cm = 1.0;  // readings at or under this are weak returns, not distances
  std::size_t min_readings_for_sigma = 2;
};

// Least-squares fit of d_M = k·d + b over every valid reading (the thesis fits the readings,
// not the per-distance means), σ per distance from the readings. Needs >= 2 distinct
// distances.
[[nodiscard]] hal::Result<Characterization> characterize(
    std::span<const CharacterizationSample> samples, const CharacterizeOptions& options = {});

// Writes the two-panel figure; the extension (.svg or .png) picks the format.
[[nodiscard]] hal::Status write_characterization_plot(const Characterization& c,
                                                      const std::filesystem::path& path);
// The SVG text itself (for tests and for embedding in reports).
[[nodiscard]] std::string characterization_svg(const Characterization& c);

}  // namespace swarmloc::sensing
