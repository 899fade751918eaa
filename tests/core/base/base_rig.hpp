// Shared by the base station's tests (test_base_station.cpp, test_assignment.cpp): a base
// over the gaussian plugin, and the schedules one unit receives, recorded as they arrive.
#pragma once

#include <catch2/catch.hpp>

#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "swarmloc/base/base_station.hpp"

namespace swarmloc::test {

// A unit of base.yaml: its targets, and its given pose (exact) for a known one.
inline base::BaseUnit unit(std::string id, std::vector<std::string> targets,
                           std::optional<geometry::Pose2> pose = std::nullopt) {
  base::BaseUnit u;
  u.id = std::move(id);
  u.targets = std::move(targets);
  if (pose) u.pose = geometry::PoseGaussian{*pose, Eigen::Matrix3d::Zero()};
  return u;
}

// A reading stamped `t`: σ 20 mm in range, 2 mrad in bearing (epoch 1 unless told).
inline transport::Measurement measurement(std::string from, std::string to, std::uint64_t seq,
                                          double rho, double theta, double t,
                                          std::uint64_t epoch = 1) {
  transport::Measurement m;
  m.header = {std::move(from), epoch, seq, t};
  m.target = std::move(to);
  m.rho = rho;
  m.theta = theta;
  m.sigma_rho = 20;
  m.sigma_theta = 0.002;
  return m;
}

inline std::unique_ptr<base::BaseStation> gaussian_base(const base::BaseConfig& cfg,
                                                        transport::Transport& transport,
                                                        hal::Clock& clock, log::LogSink log = {}) {
  auto est = plugin_host::Estimator::open("gaussian");
  REQUIRE(est.ok());
  return std::make_unique<base::BaseStation>(cfg, std::move(est).value(), transport, clock,
                                             log ? std::move(log) : log::null_sink());
}

inline void record_schedules(transport::Transport& transport, const std::string& unit,
                             std::vector<transport::Schedule>& out) {
  REQUIRE(transport
              .subscribe(transport::MessageKind::schedule, unit,
                         [&out](const transport::Message& m) {
                           out.push_back(std::get<transport::Schedule>(m));
                         })
              .ok());
}

}  // namespace swarmloc::test
