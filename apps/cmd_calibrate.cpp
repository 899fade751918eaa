// `swarmloc calibrate`: a unit's pose from readings to a landmark at known positions (thesis
// §3.4.3, eq. 3.7–3.11), iterated to convergence, with covariance and residuals.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>

#include "cli.hpp"
#include "swarmloc/plugin_host/calibration_json.hpp"

namespace swarmloc::app {

void register_calibrate(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "calibrate",
      "Calibrate a unit's pose (x, y, phi) from range-bearing readings to a landmark placed at "
      "known positions (iterative weighted least squares)");
  struct Options {
    std::string input;
    double significance = estimation::kDefaultCalibrationSignificance;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--input", o->input, "Calibration JSON (see docs/estimation.md), - for stdin")
      ->required();
  cmd->add_option("--significance", o->significance,
                  "chi-square test: exit 1 when P(chi2 >= Q) is below this (the data contradict "
                  "the claimed sigma's; docs/estimation.md); 0 turns the test off")
      ->check(in_range(0.0, 0.5))
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "One JSON object instead of text");
  cmd->callback([o] {
    constexpr std::string_view kCmd = "calibrate";
    std::string text;
    if (o->input == "-") {
      std::ostringstream ss;
      ss << std::cin.rdbuf();
      text = ss.str();
    } else {
      std::ifstream in(o->input, std::ios::binary);
      if (!in) {
        print_error(o->json, kCmd, "not_found", fmt::format("--input: cannot open {}", o->input));
        exit_with(kExitUsage);
      }
      text.assign(std::istreambuf_iterator<char>(in), {});
    }
    auto input = plugin_host::parse_calibration_input(text);
    if (!input) {
      print_error(o->json, kCmd, input.error());
      exit_with(kExitUsage);
    }
    auto r = estimation::calibrate_sensor_pose(input->points, input->initial, input->options);
    if (!r) {
      print_error(o->json, kCmd, r.error());
      exit_with(kExitFailure);
    }
    const auto fit = estimation::test_calibration_fit(input->points, input->initial, input->options,
                                                      *r, o->significance);
    // The pose is printed either way (it is the best fit); a fit the data contradict is a
    // failure, so no script takes its covariance at face value.
    // A p-value below the smallest double is 0: say so rather than print "p = 0".
    const std::string p_text =
        fit.p_value > 0.0 ? fmt::format("p = {:.3g}", fit.p_value) : std::string("p < 1e-300");
    auto contradicted = [&] {
      if (fit.consistent) return;
      print_error(false, kCmd, "inconsistent",
                  fmt::format("the readings contradict their sigma's (chi-square: Q = {:.6g} on "
                              "{} degrees of freedom, {} < {}); likely cause: {}",
                              fit.cost, fit.dof, p_text, o->significance, fit.likely_cause));
      exit_with(kExitFailure);
    };
    if (o->json) {
      auto j = plugin_host::calibration_result_to_json(*r);
      j["fit"] = plugin_host::calibration_fit_to_json(fit, o->significance);
      print_json(j);
      contradicted();
      return;
    }
    const auto& p = r->pose.mean;
    const auto& c = r->pose.cov;
    double ss_rho = 0.0;
    double ss_theta = 0.0;
    double max_rho = 0.0;
    double max_theta = 0.0;
    for (const auto& e : r->residuals) {
      ss_rho += e.rho_mm * e.rho_mm;
      ss_theta += e.theta_rad * e.theta_rad;
      max_rho = std::max(max_rho, std::abs(e.rho_mm));
      max_theta = std::max(max_theta, std::abs(e.theta_rad));
    }
    const double n = static_cast<double>(r->residuals.size());
    fmt::print("pose       x {:.1f} mm   y {:.1f} mm   phi {:.4f} rad\n", p.x_mm, p.y_mm,
               p.phi_rad);
    fmt::print("sigma      x {:.2f} mm   y {:.2f} mm   phi {:.5f} rad\n", std::sqrt(c(0, 0)),
               std::sqrt(c(1, 1)), std::sqrt(c(2, 2)));
    fmt::print("converged  after {} iterations; Q = {:.2f} for {} degrees of freedom\n",
               r->iterations, r->cost, fit.dof);
    fmt::print("chi-square {}: {}\n", p_text,
               fit.consistent ? "the residuals agree with the claimed sigma's"
                              : "the readings CONTRADICT the claimed sigma's: " + fit.likely_cause);
    fmt::print(
        "residuals  rho rms {:.2f} mm (max {:.2f}); theta rms {:.5f} rad (max {:.5f}) over {} "
        "readings\n",
        std::sqrt(ss_rho / n), max_rho, std::sqrt(ss_theta / n), max_theta, r->residuals.size());
    std::fflush(stdout);
    contradicted();
  });
}

}  // namespace swarmloc::app
