// The report's figures (report.hpp lists them), each written as SVG and PNG.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "swarmloc/sim/report.hpp"

namespace swarmloc::sim {

struct FigureInputs {
  const std::string& scenario;
  const std::vector<EstimateRecord>& estimates;
  const std::vector<MeasurementRecord>& measurements;
  const std::vector<UnitMarker>& markers;
  const std::vector<InterCalibrationRow>& table;
  const std::map<std::string, std::vector<Eigen::Vector2d>>& paths;
};

hal::Status write_figures(const FigureInputs& in, const std::filesystem::path& dir,
                          std::vector<std::filesystem::path>& out);

}  // namespace swarmloc::sim
