#include "swarmloc/accuracy/networks.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "swarmloc/geometry/angle.hpp"

namespace swarmloc::accuracy {
namespace {

using estimation::LandmarkSpec;
using estimation::Measurement;
using estimation::UnitSpec;

void add_unit(Network& n, std::string id, geometry::Pose2 pose, bool known) {
  UnitSpec u;
  u.id = std::move(id);
  if (known) u.pose = geometry::PoseGaussian{pose, Eigen::Matrix3d::Zero()};
  n.problem.units.push_back(std::move(u));
  n.truth.units.push_back(pose);
}

Eigen::Vector2d position_of(const Network& n, std::uint32_t node) {
  if (node < n.problem.units.size()) return n.truth.units[node].position();
  return n.truth.landmarks[node - n.problem.units.size()];
}

// Exact ρ, θ (sample_problem() adds the noise).
void add_measurement(Network& n, std::uint32_t from, std::uint32_t to, const NoiseModel& noise) {
  const Eigen::Vector2d d = position_of(n, to) - n.truth.units[from].position();
  for (int r = 0; r < noise.repeats; ++r) {
    Measurement m;
    m.from = from;
    m.to = to;
    m.rho_mm = d.norm();
    m.theta_rad = geometry::wrap_angle(std::atan2(d.y(), d.x()) - n.truth.units[from].phi_rad);
    m.sigma_rho_mm = noise.sigma_rho_mm;
    m.sigma_theta_rad = noise.sigma_theta_rad;
    n.problem.measurements.push_back(m);
  }
}

void mutual(Network& n, std::uint32_t a, std::uint32_t b, const NoiseModel& noise) {
  add_measurement(n, a, b, noise);
  add_measurement(n, b, a, noise);
}

// Every unit reachable by the estimators' chain from the anchors.
bool all_resolved(const Network& n) {
  const auto& p = n.problem;
  std::vector<bool> full(p.units.size(), false);
  for (std::size_t i = 0; i < p.units.size(); ++i) full[i] = p.units[i].pose.has_value();
  bool changed = true;
  while (changed) {
    changed = false;
    for (const auto& m : p.measurements) {
      // Mutual pairs: a unit seen from a full pose and seeing it back gets a full pose.
      if (full[m.from] && m.to < p.units.size() && !full[m.to]) {
        full[m.to] = true;
        changed = true;
      }
    }
  }
  return std::all_of(full.begin(), full.end(), [](bool b) { return b; });
}

}  // namespace

Network fig31_network(const NoiseModel& noise) {
  Network n;
  add_unit(n, "S1", {0.0, 0.0, 0.3}, true);
  add_unit(n, "S2", {2000.0, 1500.0, -2.0}, false);
  add_unit(n, "S3", {3500.0, -500.0, 2.5}, false);
  add_unit(n, "S4", {5000.0, 1500.0, -3.0}, true);
  add_unit(n, "S5", {6000.0, -2000.0, 1.2}, false);
  mutual(n, 0, 1, noise);
  mutual(n, 0, 2, noise);
  mutual(n, 3, 1, noise);
  mutual(n, 3, 2, noise);
  mutual(n, 1, 2, noise);
  mutual(n, 2, 4, noise);
  return n;
}

Network random_network(int units, std::uint64_t seed, const NoiseModel& noise, double range_mm,
                       int anchors, int min_neighbours) {
  std::mt19937_64 rng(seed);
  // Mean neighbours ≈ density·π·range² = 8.
  const double side = std::sqrt(units * geometry::kPi * range_mm * range_mm / 8.0);
  std::uniform_real_distribution<double> coord(0.0, side);
  std::uniform_real_distribution<double> heading(-geometry::kPi, geometry::kPi);
  for (int attempt = 0; attempt < 1000; ++attempt) {
    Network n;
    std::vector<geometry::Pose2> poses;
    while (static_cast<int>(poses.size()) < units) {
      const geometry::Pose2 p{coord(rng), coord(rng), heading(rng)};
      const bool clear = std::all_of(poses.begin(), poses.end(), [&](const geometry::Pose2& q) {
        return std::hypot(p.x_mm - q.x_mm, p.y_mm - q.y_mm) >= 600.0;
      });
      if (clear) poses.push_back(p);
    }
    // Anchors: the units nearest the corners, then the centre.
    const std::array<Eigen::Vector2d, 5> spots = {
        Eigen::Vector2d(0, 0), Eigen::Vector2d(side, side), Eigen::Vector2d(side, 0),
        Eigen::Vector2d(0, side), Eigen::Vector2d(side / 2, side / 2)};
    std::vector<bool> known(poses.size(), false);
    for (int a = 0; a < std::min<int>(anchors, 5); ++a) {
      std::size_t best = 0;
      double best_d = 1e300;
      for (std::size_t i = 0; i < poses.size(); ++i) {
        const double d = (poses[i].position() - spots[static_cast<std::size_t>(a)]).norm();
        if (!known[i] && d < best_d) {
          best = i;
          best_d = d;
        }
      }
      known[best] = true;
    }
    for (std::size_t i = 0; i < poses.size(); ++i) {
      add_unit(n, "U" + std::to_string(i + 1), poses[i], known[i]);
    }
    std::vector<int> neighbours(poses.size(), 0);
    for (std::uint32_t a = 0; a < poses.size(); ++a) {
      for (std::uint32_t b = a + 1; b < poses.size(); ++b) {
        if ((poses[a].position() - poses[b].position()).norm() <= range_mm) {
          mutual(n, a, b, noise);
          ++neighbours[a];
          ++neighbours[b];
        }
      }
    }
    const bool connected_enough = std::all_of(neighbours.begin(), neighbours.end(),
                                              [&](int k) { return k >= min_neighbours; });
    if (connected_enough && all_resolved(n)) return n;
  }
  return {};  // unreachable for sensible parameters
}

Network grid_network(int cols, int rows, double spacing_mm, int extra_pairs, std::uint64_t seed,
                     const NoiseModel& noise) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.1 * spacing_mm, 0.1 * spacing_mm);
  std::uniform_real_distribution<double> heading(-geometry::kPi, geometry::kPi);
  Network n;
  auto index = [cols](int c, int r) { return static_cast<std::uint32_t>(r * cols + c); };
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const bool corner = (c == 0 || c == cols - 1) && (r == 0 || r == rows - 1);
      add_unit(n, "G" + std::to_string(r) + "_" + std::to_string(c),
               {c * spacing_mm + jitter(rng), r * spacing_mm + jitter(rng), heading(rng)}, corner);
    }
  }
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (c + 1 < cols) mutual(n, index(c, r), index(c + 1, r), noise);
      if (r + 1 < rows) mutual(n, index(c, r), index(c, r + 1), noise);
    }
  }
  std::uniform_int_distribution<int> col(0, cols - 2);
  std::uniform_int_distribution<int> row(0, rows - 2);
  for (int k = 0; k < extra_pairs; ++k) {
    const int c = col(rng);
    const int r = row(rng);
    mutual(n, index(c, r), index(c + 1, r + 1), noise);
  }
  return n;
}

Network shared_heading_network(double sigma_phi_rad, int landmarks, int repeats,
                               const NoiseModel& noise) {
  Network n;
  add_unit(n, "K", {0.0, 0.0, 0.4}, true);
  // Position known to 1 mm: a proper prior, so K is a 3-dof state like any surveyed unit.
  n.problem.units[0].pose->cov =
      Eigen::Vector3d(1.0, 1.0, sigma_phi_rad * sigma_phi_rad).asDiagonal();
  NoiseModel repeated = noise;
  repeated.repeats = repeats;
  for (int i = 0; i < landmarks; ++i) {
    const double angle = -0.6 + 1.2 * i / std::max(1, landmarks - 1);
    const double range = 3000.0 + 500.0 * i;
    n.problem.landmarks.push_back(LandmarkSpec{"L" + std::to_string(i + 1)});
    n.truth.landmarks.emplace_back(range * std::cos(angle + 0.4), range * std::sin(angle + 0.4));
  }
  for (int i = 0; i < landmarks; ++i) {
    add_measurement(n, 0, static_cast<std::uint32_t>(1 + i), repeated);
  }
  return n;
}

}  // namespace swarmloc::accuracy
