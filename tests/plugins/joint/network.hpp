// Test networks for the estimator plugins, built straight on the C ABI structs so the tests
// need nothing but the plugin: true poses, a measurement topology, and noisy (or exact)
// measurements drawn from the truth with the model of thesis eq. 4.6 / 4.7.
#pragma once

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "swarmloc/estimator_abi.h"

namespace swarmloc::test {

constexpr double kPi = std::numbers::pi;

inline double wrap(double a) {
  return a - 2.0 * kPi * std::floor((a + kPi) / (2.0 * kPi));
}

struct TruePose {
  double x, y, phi;
};

struct Edge {
  unsigned from, to;
};

class Network {
 public:
  std::vector<std::string> ids;
  std::vector<TruePose> truth;  // units then landmarks (phi ignored for landmarks)
  std::vector<int> known;       // per unit
  unsigned unit_count = 0;
  std::vector<Edge> edges;
  double sigma_rho = 25.0;
  double sigma_theta = 0.002;

  void add_unit(std::string id, TruePose pose, bool is_known) {
    ids.insert(ids.begin() + unit_count, std::move(id));
    truth.insert(truth.begin() + unit_count, pose);
    known.push_back(is_known ? 1 : 0);
    ++unit_count;
  }
  void add_landmark(std::string id, double x, double y) {
    ids.push_back(std::move(id));
    truth.push_back({x, y, 0.0});
  }
  void mutual(unsigned a, unsigned b) {
    edges.push_back({a, b});
    edges.push_back({b, a});
  }

  // Measurements from the truth; noise from `rng` when given, exact otherwise.
  std::vector<swl_measurement> measure(std::mt19937_64* rng, int repeats = 1) const {
    std::normal_distribution<double> n01(0.0, 1.0);
    std::vector<swl_measurement> out;
    for (int r = 0; r < repeats; ++r) {
      for (const Edge& e : edges) {
        const TruePose& a = truth[e.from];
        const TruePose& b = truth[e.to];
        swl_measurement m{};
        m.from = e.from;
        m.to = e.to;
        m.rho = std::hypot(b.x - a.x, b.y - a.y);
        m.theta = wrap(std::atan2(b.y - a.y, b.x - a.x) - a.phi);
        m.sigma_rho = sigma_rho;
        m.sigma_theta = sigma_theta;
        if (rng != nullptr) {
          m.rho += sigma_rho * n01(*rng);
          m.theta = wrap(m.theta + sigma_theta * n01(*rng));
        }
        out.push_back(m);
      }
    }
    return out;
  }

  std::vector<swl_unit> units() const {
    std::vector<swl_unit> out(unit_count);
    for (unsigned i = 0; i < unit_count; ++i) {
      out[i].id = ids[i].c_str();
      out[i].known = known[i];
      if (known[i] != 0) {
        out[i].pose[0] = truth[i].x;
        out[i].pose[1] = truth[i].y;
        out[i].pose[2] = truth[i].phi;
      }
    }
    return out;
  }
  std::vector<swl_landmark> landmarks() const {
    std::vector<swl_landmark> out;
    for (std::size_t i = unit_count; i < ids.size(); ++i) out.push_back({ids[i].c_str()});
    return out;
  }
};

// Owns the arrays of one problem and of its solution.
struct Instance {
  std::vector<swl_unit> units;
  std::vector<swl_landmark> landmarks;
  std::vector<swl_measurement> measurements;
  std::vector<swl_unit_estimate> unit_estimates;
  std::vector<swl_landmark_estimate> landmark_estimates;
  swl_problem problem{};
  swl_solution solution{};

  Instance(const Network& net, std::vector<swl_measurement> m)
      : units(net.units()), landmarks(net.landmarks()), measurements(std::move(m)) {
    finish();
  }
  void finish() {
    unit_estimates.assign(units.size(), swl_unit_estimate{});
    landmark_estimates.assign(landmarks.size(), swl_landmark_estimate{});
    problem.unit_count = static_cast<uint32_t>(units.size());
    problem.units = units.data();
    problem.landmark_count = static_cast<uint32_t>(landmarks.size());
    problem.landmarks = landmarks.data();
    problem.measurement_count = static_cast<uint32_t>(measurements.size());
    problem.measurements = measurements.data();
    solution.units = unit_estimates.data();
    solution.landmarks = landmark_estimates.data();
  }
};

// Thesis Fig. 3.1: five units, S1 and S4 known; S2 and S3 are seen from the known units and
// from each other, S5 only from S3 (§3.1: "The pose of Sensor 5 can then be estimated based on
// the estimated pose of Sensor 3").
inline Network fig31_network() {
  Network n;
  n.add_unit("S1", {0.0, 0.0, 0.3}, true);
  n.add_unit("S2", {2000.0, 1500.0, -2.0}, false);
  n.add_unit("S3", {3500.0, -500.0, 2.5}, false);
  n.add_unit("S4", {5000.0, 1500.0, -3.0}, true);
  n.add_unit("S5", {6000.0, -2000.0, 1.2}, false);
  n.mutual(0, 1);
  n.mutual(0, 2);
  n.mutual(3, 1);
  n.mutual(3, 2);
  n.mutual(1, 2);
  n.mutual(2, 4);
  return n;
}

}  // namespace swarmloc::test
