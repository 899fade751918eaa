// `swarmloc estimate`: one estimation problem in (JSON, docs/cli.md), one solution out, with
// the estimator plugin chosen by --plugin, by the base-station config, or the default.
#include <fmt/format.h>

#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <unistd.h>

#include "cli.hpp"
#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/plugin_host/config.hpp"
#include "swarmloc/plugin_host/plugin.hpp"
#include "swarmloc/plugin_host/problem_json.hpp"

namespace swarmloc::app {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The whole input, from a file or (for "-" or nothing) stdin, at most kMaxProblemBytes: a
// regular file (not /dev/zero, a FIFO or a directory), or that much of stdin.
std::optional<std::string> read_input(const std::string& path, std::string* why) {
  constexpr std::size_t kMax = plugin_host::kMaxProblemBytes;
  if (path.empty() || path == "-") {
    // A user who typed `swarmloc estimate` alone would otherwise see nothing happen.
    if (::isatty(STDIN_FILENO))
      std::cerr << "swarmloc estimate: reading the problem from stdin (Ctrl-D to end; --help for "
                   "the format)"
                << std::endl;
    std::string text;
    std::array<char, 65536> buf{};
    while (std::cin.read(buf.data(), buf.size()) || std::cin.gcount() > 0) {
      text.append(buf.data(), static_cast<std::size_t>(std::cin.gcount()));
      if (text.size() > kMax) {
        *why = fmt::format("stdin: more than the {} MiB a problem may have", kMax >> 20);
        return std::nullopt;
      }
    }
    return text;
  }
  auto text = config::read_text_file(path, kMax);
  if (!text) {
    *why = text.error().with_context("--input " + path).describe();
    return std::nullopt;
  }
  return std::move(text).value();
}

void print_text(const estimation::Problem& p, const estimation::Solution& s,
                std::string_view name) {
  fmt::print("estimator: {}\n", name);
  for (std::size_t i = 0; i < p.units.size(); ++i) {
    const auto& e = s.units[i];
    const auto& id = p.units[i].id;
    const auto& c = e.pose.cov;
    switch (e.resolution) {
      case estimation::Resolution::full_pose:
        fmt::print(
            "unit {:<10} x {:10.1f} mm  y {:10.1f} mm  phi {:8.4f} rad   σ {:.1f} mm, {:.1f} mm, "
            "{:.4f} rad{}\n",
            id, e.pose.mean.x_mm, e.pose.mean.y_mm, e.pose.mean.phi_rad, std::sqrt(c(0, 0)),
            std::sqrt(c(1, 1)), std::sqrt(c(2, 2)), p.units[i].pose ? "  (known)" : "");
        break;
      case estimation::Resolution::position_only:
        fmt::print(
            "unit {:<10} x {:10.1f} mm  y {:10.1f} mm  phi     (unobservable)   σ {:.1f} mm, "
            "{:.1f} mm\n",
            id, e.pose.mean.x_mm, e.pose.mean.y_mm, std::sqrt(c(0, 0)), std::sqrt(c(1, 1)));
        break;
      case estimation::Resolution::unresolved:
        fmt::print("unit {:<10} unresolved\n", id);
        break;
    }
  }
  for (std::size_t i = 0; i < p.landmarks.size(); ++i) {
    const auto& e = s.landmarks[i];
    if (e.resolution == estimation::Resolution::unresolved) {
      fmt::print("landmark {:<6} unresolved\n", p.landmarks[i].id);
      continue;
    }
    fmt::print("landmark {:<6} x {:10.1f} mm  y {:10.1f} mm   σ {:.1f} mm, {:.1f} mm\n",
               p.landmarks[i].id, e.position.mean.x(), e.position.mean.y(),
               std::sqrt(e.position.cov(0, 0)), std::sqrt(e.position.cov(1, 1)));
  }
}

}  // namespace

void register_estimate(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "estimate",
      "Estimate unit poses and landmark positions from range-bearing measurements (JSON in, "
      "JSON out; lengths in mm, angles in rad)");
  struct Options {
    std::string plugin;
    std::optional<std::string> params;
    std::string config;
    std::string input;
    bool json = false;  // accepted for symmetry with other commands: JSON is the default
    bool text = false;
    bool compact = false;
    bool stats = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--plugin", o->plugin,
                  "Estimator plugin name (libswarmloc_estimator_NAME.so) or path; overrides "
                  "--config; default gaussian");
  cmd->add_option("--params", o->params, "Plugin parameters as a JSON object; overrides --config");
  cmd->add_option("--config", o->config,
                  "Base-station YAML whose `estimator: {plugin, params}` selects the plugin");
  cmd->add_option("--input", o->input, "Problem JSON file, or - for stdin (the default)");
  cmd->add_flag("--json", o->json,
                "JSON output (the default; kept for symmetry with other commands)");
  cmd->add_flag("--text", o->text, "Human-readable table instead of JSON");
  cmd->add_flag("--compact", o->compact, "One-line JSON");
  cmd->add_flag("--stats", o->stats, "Print parse/solve/write times to stderr");
  cmd->callback([o] {
    constexpr std::string_view kCmd = "estimate";
    // Errors always go to stderr as one line: stdout carries only the solution.
    auto fail = [&](int code, const std::string& message) {
      print_error(false, kCmd, "error", message);
      exit_with(code);
    };
    plugin_host::EstimatorSelection sel;
    if (!o->config.empty()) {
      auto s = plugin_host::estimator_selection_from_yaml_file(o->config);
      if (!s) fail(kExitUsage, s.error().message);
      sel = *s;
    }
    auto chosen = plugin_host::override_selection(
        sel, o->plugin.empty() ? std::nullopt : std::optional<std::string>(o->plugin), o->params);
    if (!chosen) fail(kExitUsage, chosen.error().message);

    const auto t0 = Clock::now();
    std::string why;
    auto text = read_input(o->input, &why);
    if (!text) fail(kExitUsage, why);
    auto problem = plugin_host::parse_problem(*text);
    if (!problem) fail(kExitUsage, problem.error().message);
    const double parse_ms = ms_since(t0);

    const auto t1 = Clock::now();
    auto est = plugin_host::Estimator::open(chosen->plugin, chosen->params_json);
    // Not found, not loadable or refusing its params: the plugin named by --plugin or --config.
    if (!est) fail(kExitUsage, est.error().message);
    const double load_ms = ms_since(t1);

    const auto t2 = Clock::now();
    auto solution = est->solve(*problem);
    if (!solution) fail(kExitFailure, solution.error().message);
    const double solve_ms = ms_since(t2);

    const auto t3 = Clock::now();
    if (o->text)
      print_text(*problem, *solution, est->name());
    else
      print_json(plugin_host::solution_to_json(est->name(), *problem, *solution), o->compact);
    std::cout.flush();
    const double write_ms = ms_since(t3);
    if (o->stats)
      fmt::print(stderr,
                 "swarmloc estimate: {} units, {} landmarks, {} measurements; parse {:.2f} ms, "
                 "load {:.2f} ms, solve {:.2f} ms, write {:.2f} ms\n",
                 problem->units.size(), problem->landmarks.size(), problem->measurements.size(),
                 parse_ms, load_ms, solve_ms, write_ms);
  });
}

}  // namespace swarmloc::app
