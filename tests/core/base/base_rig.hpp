// Shared by the base station's tests (test_base_station.cpp, test_assignment.cpp): a base
// over the gaussian plugin, and the schedules one unit receives, recorded as they arrive.
#pragma once

#include <catch2/catch.hpp>

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "swarmloc/base/base_station.hpp"

namespace swarmloc::test {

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
