// `swarmloc accuracy`: how close an estimator plugin comes to the Cramér–Rao bound.
//   swarmloc accuracy --input problem.json --truth truth.json --plugin P --trials N [--json]
//   swarmloc accuracy --network fig-3.1|random50 --plugin P --trials N [--export DIR]
// Re-draws every measurement (and every known unit's prior) from the truth with the σ the
// problem states, solves each draw with the plugin, and reports per node the RMSE, √CRLB,
// their ratio and the mean NEES with its 95 % χ² band. truth.json is documented in
// docs/estimators.md and swarmloc/accuracy/accuracy.hpp.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "build_info.hpp"
#include "cli.hpp"
#include "swarmloc/accuracy/accuracy.hpp"
#include "swarmloc/accuracy/networks.hpp"
#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/plugin_host/plugin.hpp"
#include "swarmloc/plugin_host/problem_json.hpp"

namespace swarmloc::app {

namespace {

struct AccuracyArgs {
  std::string input;
  std::string truth;
  std::string network;
  std::string export_dir;
  std::string plugin = "joint";
  std::string params = "{}";
  int trials = 500;
  std::uint64_t seed = 1;
  double outliers = 0.0;
  bool json = false;
};

constexpr const char* kCommand = "accuracy";

// A problem or truth file, at most kMaxProblemBytes of a regular file; false and `why` if not.
bool read_file(const std::string& path, std::string& text, std::string& why) {
  auto t = config::read_text_file(path, plugin_host::kMaxProblemBytes);
  if (!t) {
    why = t.error().with_context("cannot read " + path).describe();
    return false;
  }
  text = std::move(t).value();
  return true;
}

[[noreturn]] void fail(const AccuracyArgs& a, int code, std::string_view kind,
                       const std::string& message) {
  print_error(a.json, kCommand, kind, message);
  exit_with(code);
}

void print_text(const AccuracyArgs& a, const accuracy::Report& r) {
  std::cout << fmt::format(
      "accuracy of '{}' over {} trials ({} failed) against the Cramér-Rao bound\n", a.plugin,
      r.trials, r.failed_trials);
  if (r.failed_trials > 0) std::cout << "  first failure: " << r.first_failure << "\n";
  std::cout << fmt::format("{:<10} {:>9} {:>9} {:>6} {:>9} {:>9} {:>9} {:>6} {:>7} {:>15}\n",
                           "node", "RMSE mm", "√CRLB mm", "ratio", "claim mm", "φ RMSE", "√CRLB φ",
                           "ratio", "NEES", "95 % band");
  for (const auto& s : r.nodes) {
    const bool full = s.resolution == estimation::Resolution::full_pose;
    std::cout << fmt::format(
        "{:<10} {:>9.2f} {:>9.2f} {:>6.3f} {:>9.2f} {:>9} {:>9} {:>6} {:>5.2f}/{} "
        "{:>6.2f}..{:<6.2f}{}\n",
        s.id, s.rmse_position_mm, s.crlb_position_mm, s.ratio_position, s.claimed_position_mm,
        full ? fmt::format("{:.5f}", s.rmse_phi_rad) : "-",
        full ? fmt::format("{:.5f}", s.crlb_phi_rad) : "-",
        full ? fmt::format("{:.3f}", s.ratio_phi) : "-", s.nees_mean, s.nees_dof, s.nees_low,
        s.nees_high, (s.nees_mean < s.nees_low || s.nees_mean > s.nees_high) ? "  outside" : "");
  }
  std::cout << fmt::format(
      "network: RMSE {:.2f} mm, √CRLB {:.2f} mm, ratio {:.3f}; NEES/dof {:.3f} (χ² band "
      "{:.3f}..{:.3f}, trial-spread CI {:.3f}..{:.3f}); {}/{} nodes inside their NEES band\n",
      r.rmse_position_mm, r.crlb_position_mm, r.ratio_position, r.nees_per_dof, r.nees_per_dof_low,
      r.nees_per_dof_high, r.nees_per_dof_ci_low, r.nees_per_dof_ci_high, r.nodes_nees_in_band,
      r.nodes.size());
}

void run(const AccuracyArgs& a) {
  estimation::Problem problem;
  accuracy::Truth truth;
  if (!a.network.empty()) {
    accuracy::Network n;
    if (a.network == "fig-3.1" || a.network == "fig3.1") {  // the scenario's spelling, or short
      n = accuracy::fig31_network();
    } else if (a.network == "random50") {
      n = accuracy::random_network(50, 4);
    } else {
      fail(a, kExitUsage, "usage",
           "--network: unknown network '" + a.network + "' (known: fig-3.1, random50)");
    }
    problem = std::move(n.problem);
    truth = std::move(n.truth);
  } else {
    if (a.input.empty() || a.truth.empty()) {
      fail(a, kExitUsage, "usage", "give --input and --truth, or --network");
    }
    std::string text;
    std::string why;
    if (!read_file(a.input, text, why)) fail(a, kExitUsage, "not_found", why);
    auto p = plugin_host::parse_problem(text);
    if (!p) fail(a, kExitFailure, "invalid_argument", a.input + ": " + p.error().message);
    problem = std::move(p.value());
    if (!read_file(a.truth, text, why)) fail(a, kExitUsage, "not_found", why);
    auto t = accuracy::parse_truth(text, problem);
    if (!t) fail(a, kExitFailure, "invalid_argument", a.truth + ": " + t.error().message);
    truth = std::move(t.value());
  }
  if (!a.export_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(a.export_dir, ec);
    std::ofstream pj(std::filesystem::path(a.export_dir) / "problem.json");
    std::ofstream tj(std::filesystem::path(a.export_dir) / "truth.json");
    if (!pj || !tj) fail(a, kExitUsage, "io", "cannot write into " + a.export_dir);
    pj << plugin_host::problem_to_json(problem).dump(2) << "\n";
    tj << accuracy::truth_to_json(truth, problem).dump(2) << "\n";
  }
  auto opened = plugin_host::Estimator::open(a.plugin, a.params);
  if (!opened)
    fail(a, kExitUsage, hal::to_string(opened.error().kind).data(), opened.error().describe());
  auto est = std::make_shared<plugin_host::Estimator>(std::move(opened.value()));
  accuracy::MonteCarloOptions o;
  o.trials = a.trials;
  o.seed = a.seed;
  o.outliers.fraction = a.outliers;
  auto report = accuracy::run_monte_carlo(
      problem, truth, [est](const estimation::Problem& p) { return est->solve(p); }, o);
  if (!report)
    fail(a, kExitFailure, hal::to_string(report.error().kind).data(), report.error().describe());
  if (a.json) {
    nlohmann::json j = accuracy::report_to_json(*report);
    j["estimator"] = a.plugin;
    j["seed"] = a.seed;
    j["outlier_fraction"] = a.outliers;
    j["provenance"] = {
        {"swarmloc_version", version()},
        {"git_commit", git_commit()},
        {"network", a.network.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.network)},
        {"input", a.input.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.input)},
        {"truth", a.truth.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.truth)},
        {"plugin", a.plugin},
        {"params", nlohmann::json::parse(a.params, nullptr, false)},
        {"trials", a.trials},
        {"seed", a.seed},
        {"outliers", a.outliers}};
    print_json(j);
  } else {
    print_text(a, *report);
  }
}

}  // namespace

void register_accuracy(CLI::App& root) {
  auto args = std::make_shared<AccuracyArgs>();
  CLI::App* cmd = root.add_subcommand(
      "accuracy",
      "Monte-Carlo an estimator plugin against the Cramér-Rao bound (RMSE/√CRLB, NEES)");
  cmd->add_option("--input", args->input,
                  "problem.json (docs/estimation.md); its ρ, θ are ignored");
  cmd->add_option("--truth", args->truth, "truth.json: true poses of units and landmarks by id");
  cmd->add_option("--network", args->network,
                  "built-in network instead of files: fig-3.1 (thesis Fig. 3.1), random50");
  cmd->add_option("--export", args->export_dir, "also write the problem.json and truth.json used");
  cmd->add_option("--plugin", args->plugin, "estimator plugin name or path")->capture_default_str();
  cmd->add_option("--params", args->params, "plugin params, a JSON object")->capture_default_str();
  cmd->add_option("--trials", args->trials, "Monte-Carlo trials")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "random seed")
      ->check(whole_number(0, kMaxSeed))
      ->capture_default_str();
  cmd->add_option("--outliers", args->outliers,
                  "fraction of ranges replaced by outliers (missed landmark, 1 cm weak return)")
      ->check(in_range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "one JSON report on stdout");
  cmd->callback([args] { run(*args); });
}

}  // namespace swarmloc::app
