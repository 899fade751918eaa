// Reference networks for accuracy studies, tests and benchmarks: a topology (a Problem whose
// measurements carry σ but whose ρ, θ are exact) with its truth. Draw noisy instances with
// sample_problem().
#pragma once

#include <cstdint>

#include "swarmloc/accuracy/accuracy.hpp"

namespace swarmloc::accuracy {

struct Network {
  estimation::Problem problem;
  Truth truth;
};

struct NoiseModel {
  double sigma_rho_mm = 25.0;      // LiDAR-Lite v3 below 5 m (thesis §3.4.2)
  double sigma_theta_rad = 0.002;  // angular σ, mostly ~0.002 rad (thesis §3.4.2)
  int repeats = 1;                 // independent samples of every directed pair
};

// Thesis Fig. 3.1: five units, S1 and S4 known (exact); S2 and S3 are seen from the known
// units and from each other, S5 only from S3 — every pair measures both ways.
[[nodiscard]] Network fig31_network(const NoiseModel& noise = {});

// `units` units placed uniformly at random (at least 600 mm apart: LiDAR-Lite minimum range)
// in a square sized for a mean of about eight neighbours within `range_mm`; every pair within
// range measures both ways; the `anchors` units nearest the corners and centre are known
// exactly. Random headings. Deterministic in `seed`; the layout is re-drawn until every unit
// is resolvable and has at least `min_neighbours` neighbours. (A unit with one neighbour has
// just the two ranges of that pair along its line of sight: if one is an outlier, no estimator
// can tell which, so outlier studies need min_neighbours ≥ 2, and 3 leaves a margin.)
[[nodiscard]] Network random_network(int units, std::uint64_t seed, const NoiseModel& noise = {},
                                     double range_mm = 3500.0, int anchors = 3,
                                     int min_neighbours = 3);

// A cols × rows grid with `spacing_mm` (jittered by ±10 %), mutual measurements between grid
// neighbours plus `extra_pairs` random diagonal pairs, anchors at the four corners. The
// benchmark network: 40 × 25 with 65 extra pairs is 1000 units and 4000 measurements.
[[nodiscard]] Network grid_network(int cols, int rows, double spacing_mm, int extra_pairs,
                                   std::uint64_t seed, const NoiseModel& noise = {});

// The thesis's shared-heading point (§4.1, the σφ term of eq. 4.18): one unit K at a position known
// to 1 mm whose heading is known only to σφ, measuring `landmarks` landmarks `repeats` times each.
// Every bearing K takes shares K's heading error, so repeating them cannot shrink it.
[[nodiscard]] Network shared_heading_network(double sigma_phi_rad, int landmarks, int repeats,
                                             const NoiseModel& noise = {});

}  // namespace swarmloc::accuracy
