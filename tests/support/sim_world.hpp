// Shared by the tests that build a sim::World by hand (runtime, harness): a standalone
// two-colour landmark in one line.
#pragma once

#include <catch2/catch.hpp>

#include <string>

#include "swarmloc/sim/world.hpp"

namespace swarmloc::test {

inline void add_landmark(sim::World& w, std::string id, Eigen::Vector2d position, const char* top,
                         const char* bottom) {
  sim::LandmarkSpec l;
  l.id = std::move(id);
  l.position = position;
  l.look.top = *sim::colour_by_name(top);
  l.look.bottom = *sim::colour_by_name(bottom);
  REQUIRE(w.add_landmark(l).ok());
}

}  // namespace swarmloc::test
