// Shared fixture: a simulated bus behind an in-memory stream on a ManualClock.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "swarmloc/dynamixel/bus.hpp"
#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/dynamixel/sim/sim_stream.hpp"
#include "swarmloc/hal/clock.hpp"

namespace dxltest {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;

inline Bytes hex(const std::string& s) {
  Bytes out;
  for (std::size_t i = 0; i < s.size();) {
    if (s[i] == ' ') {
      ++i;
      continue;
    }
    out.push_back(static_cast<std::uint8_t>(std::stoul(s.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  return out;
}

struct SimFixture {
  swarmloc::hal::ManualClock clock;
  swarmloc::dxl::sim::SimBus sim;
  swarmloc::dxl::sim::SimStream stream{sim, clock, 57600};
  swarmloc::dxl::BusOptions options = [] {
    swarmloc::dxl::BusOptions o;
    o.baud = 57600;
    o.adapter_latency = 1ms;
    o.margin = 2ms;
    return o;
  }();
  swarmloc::dxl::Bus bus{stream, clock, options};

  explicit SimFixture(std::vector<std::uint8_t> ids = {1}) {
    for (auto id : ids) sim.add(id);
  }
  swarmloc::dxl::sim::SimXl430& servo(std::uint8_t id) { return *sim.servo(id); }
  void set_options(const swarmloc::dxl::BusOptions& o) {
    options = o;
    bus.set_options(o);
  }
};

}  // namespace dxltest
