// `swarmloc replay --log FILE [--plugin P] [--params JSON] [--out DIR] [--json]` and
// `swarmloc compare --log FILE --plugin A --plugin B ... [--params-for A=JSON] [--out DIR]`:
// a base station's log (written by `sim --out` and `base --record`) run again through the base
// station's loop with any estimator, scored as `sim` scores when the log has the truth
// (docs/replay.md).
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>

#include "cli.hpp"
#include "swarmloc/harness/replay.hpp"
#include "swarmloc/jsonfmt/jsonfmt.hpp"
#include "swarmloc/plot/figure.hpp"
#include "view_cli.hpp"

namespace swarmloc::app {

namespace {

using nlohmann::json;

struct ReplayCliOptions {
  std::string log, plugin, params, out;
  std::vector<std::string> plugins, params_for;
  bool json = false;
  bool realtime = false;
  ViewCliOptions view;
};

// A log that cannot be read is bad input (exit 2); a plugin that cannot be opened, too.
harness::ReplayResult run_replay(std::string_view cmd, bool json_out, const std::string& log,
                                 const harness::ReplayOptions& ro) {
  auto r = harness::replay_log(log, ro);
  if (!r) {
    print_error(json_out, cmd, r.error());
    exit_with(kExitUsage);
  }
  return std::move(r).value();
}

std::string value_or_dash(const std::optional<double>& v, const char* spec = "{:.1f}") {
  return v ? fmt::format(fmt::runtime(spec), *v) : std::string("-");
}

void replay(const ReplayCliOptions& o) {
  check_out_dir("replay", o.json, o.out);
  harness::ReplayOptions ro;
  ro.plugin = o.plugin;
  ro.params_json = o.params;
  ro.realtime = o.realtime;
  // --view: the replayed base station, with the simulator's truth where the log has it.
  const std::shared_ptr<ViewFeed> viewer = ViewFeed::start(o.view, "replay", o.json);
  if (viewer)
    ro.on_step = [viewer](const base::BaseStation& b, double now_s, const record::Truth* truth) {
      if (!viewer->due()) return;
      view::SnapshotExtras ex;
      ex.source = "replay";
      ex.now_s = now_s;
      if (truth) {
        ex.truth_units = truth->units;
        ex.truth_landmarks = truth->landmarks;
      }
      viewer->publish(b, ex);
    };
  auto r = run_replay("replay", o.json, o.log, ro);
  r.report.set_provenance({{"command", "swarmloc replay"},
                           {"log", std::filesystem::absolute(o.log).string()},
                           {"plugin", r.plugin},
                           {"params", json::parse(r.params_json, nullptr, false)}});
  std::vector<std::filesystem::path> files;
  if (!o.out.empty()) {
    auto w = r.report.write(o.out);
    if (!w) {
      print_error(o.json, "replay", w.error());
      exit_with(kExitFailure);
    }
    files = std::move(w).value();
    if (r.has_smoothed) {
      // The smoothed answers, in estimates.csv's columns (no covariance: zeros).
      const auto path = std::filesystem::path(o.out) / "estimates_smoothed.csv";
      std::ofstream f(path);
      f << sim::estimates_csv(r.smoothed);
      if (!f) {
        print_error(o.json, "replay", "io", fmt::format("cannot write '{}'", path.string()));
        exit_with(kExitFailure);
      }
      files.push_back(path);
    }
  }
  auto j = json::parse(r.report.metrics_json(), nullptr, false);
  if (o.json) {
    if (!o.out.empty()) j["out"] = std::filesystem::absolute(o.out).string();
    print_json(j);
    return;
  }
  fmt::print("replay of {} ({:.0f} s of log, {} measurements) through {} in {:.1f} s wall{}\n",
             o.log, r.duration_s, r.received, r.plugin, r.wall_s,
             r.truncated ? "; the log ends in a torn record (its writer was killed)" : "");
  if (r.experiment.empty())
    fmt::print("  (no truth in the log: a base station's own log is replayed, not scored)\n");
  for (const auto& [k, v] : j["metrics"].items()) fmt::print("  {:<28} {}\n", k, v.dump());
  if (!o.out.empty()) {
    fmt::print("report: {}\n", (std::filesystem::absolute(o.out) / "report.json").string());
    for (const auto& f : files)
      if (f.extension() == ".svg") fmt::print("  plot: {}\n", f.string());
  }
}

// ---- compare --------------------------------------------------------------------------------

struct Entry {
  std::string label;  // the plugin, "#2" added when one is given twice
  harness::ReplayResult result;
  harness::ErrorStats stats;
  std::optional<harness::ErrorStats> smoothed;  // the estimator gives smoothed estimates
};

double mean_ms(const std::vector<double>& s) {
  if (s.empty()) return 0;
  double sum = 0;
  for (double v : s) sum += v;
  return 1e3 * sum / static_cast<double>(s.size());
}

json entry_json(const Entry& e) {
  const auto& s = e.stats;
  json j = {{"estimator", e.label},
            {"plugin", e.result.plugin},
            {"params", json::parse(e.result.params_json, nullptr, false)},
            {"solves", e.result.solve_s.size()},
            {"solve_ms_mean", mean_ms(e.result.solve_s)},
            {"wall_s", e.result.wall_s}};
  j.update(harness::error_stats_json(s));
  const auto put = [&](const char* k, const std::optional<double>& v) {
    j[k] = v ? json(*v) : json(nullptr);
  };
  put("nees_per_dof", s.nees_per_dof);
  put("nees_low", s.nees_low);
  put("nees_high", s.nees_high);
  if (e.smoothed) j["smoothed"] = harness::error_stats_json(*e.smoothed);
  return j;
}

std::string table(const std::vector<Entry>& entries) {
  std::string t = fmt::format("{:<14} {:>8} {:>8} {:>8} {:>7} {:>9} {:>9} {:>22} {:>9}\n",
                              "estimator", "RMSE", "median", "p95", ">300mm", "estimated",
                              "within1%", "NEES/dof [95% band]", "solve ms");
  const auto row = [&](const std::string& label, const harness::ErrorStats& s,
                       const std::string& solve_ms) {
    const std::string nees =
        s.nees_per_dof
            ? fmt::format(
                  "{:.2f} [{:.2f}, {:.2f}]{}", *s.nees_per_dof, *s.nees_low, *s.nees_high,
                  *s.nees_per_dof >= *s.nees_low && *s.nees_per_dof <= *s.nees_high ? "" : " !")
            : std::string("-");
    t += fmt::format("{:<14} {:>8} {:>8} {:>8} {:>6.1f}% {:>9.3f} {:>9} {:>22} {:>9}\n", label,
                     value_or_dash(s.score.position_rmse_mm),
                     value_or_dash(s.score.median_error_mm), value_or_dash(s.p95_error_mm),
                     100 * s.gross_fraction, s.score.estimated_fraction,
                     value_or_dash(s.score.within_1pct_fraction, "{:.3f}"), nees, solve_ms);
  };
  bool any_smoothed = false;
  for (const auto& e : entries) {
    row(e.label, e.stats, fmt::format("{:.2f}", mean_ms(e.result.solve_s)));
    if (e.smoothed) row("  smoothed", *e.smoothed, "-");
    any_smoothed = any_smoothed || e.smoothed;
  }
  t += "errors in mm over every unknown unit at every scoring instant; '!' = NEES outside its "
       "band\n";
  if (any_smoothed)
    t += "smoothed: the estimator's last answer for each past instant before it left its "
         "window (non-causal)\n";
  return t;
}

constexpr plot::Rgb kColours[] = {{31, 119, 180},  {214, 39, 40},  {44, 160, 44},
                                  {148, 103, 189}, {255, 127, 14}, {140, 86, 75}};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// One figure: each estimator's median error over the units at each scoring instant (solid) and
// its 90th percentile (dashed).
hal::Result<std::vector<std::filesystem::path>> write_error_figure(
    const std::vector<Entry>& entries, const std::filesystem::path& stem,
    const std::string& title) {
  std::vector<std::map<double, std::vector<double>>> by_time(entries.size());
  std::vector<double> all;
  double tmax = 1;
  for (std::size_t i = 0; i < entries.size(); ++i)
    for (const auto& e : entries[i].result.report.estimates()) {
      const double err = (e.estimate - e.truth).norm();
      by_time[i][e.t].push_back(err);
      all.push_back(err);
      tmax = std::max(tmax, e.t);
    }
  double top = 10;
  for (const auto& m : by_time)
    for (const auto& [t, v] : m) top = std::max(top, quantile(v, 0.9));
  top = plot::nice_range(0, std::min(top, std::max(10.0, quantile(all, 0.98))) * 1.1).second;
  std::vector<plot::LegendEntry> legend;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto c = kColours[i % std::size(kColours)];
    legend.push_back({entries[i].label + " median", {plot::Mark::line, c, 6}});
    legend.push_back({entries[i].label + " 90th percentile", {plot::Mark::dashed_line, c, 6}});
  }
  const int width = static_cast<int>(85 + 660 + 15 + plot::legend_width(legend) + 20);
  return plot::write_figure(stem, width, 470, [&](plot::Canvas& c) {
    const plot::Axes ax({85, 60, 660, 340}, {0, plot::nice_range(0, tmax).second}, {0, top});
    ax.frame(c, title, "time (s)", "position error (mm)");
    ax.clip(c);
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const auto colour = kColours[i % std::size(kColours)];
      std::vector<plot::Point> med, p90;
      for (const auto& [t, v] : by_time[i]) {
        med.push_back(ax.map(t, quantile(v, 0.5)));
        p90.push_back(ax.map(t, quantile(v, 0.9)));
      }
      c.polyline(p90, {colour, 1.5, 1.0, true});
      c.polyline(med, {colour, 2.5});
    }
    c.unclip();
    plot::draw_legend(c, ax.box().x + ax.box().w + 15, ax.box().y, legend);
  });
}

// "A=JSON" → (A, JSON); an entry without '=' or a JSON that is not an object is a usage error.
std::map<std::string, std::string> params_for(const ReplayCliOptions& o) {
  std::map<std::string, std::string> out;
  for (const auto& s : o.params_for) {
    const auto eq = s.find('=');
    const auto bad = [&](const std::string& why) {
      print_error(o.json, "compare", "usage", fmt::format("--params-for '{}': {}", s, why));
      exit_with(kExitUsage);
    };
    if (eq == std::string::npos || eq == 0) bad("expected PLUGIN=JSON");
    const std::string name = s.substr(0, eq), params = s.substr(eq + 1);
    if (!json::parse(params, nullptr, false).is_object()) bad("the params must be a JSON object");
    if (std::find(o.plugins.begin(), o.plugins.end(), name) == o.plugins.end())
      bad(fmt::format("'{}' is not one of the --plugin given", name));
    out[name] = params;
  }
  return out;
}

void compare(const ReplayCliOptions& o) {
  check_out_dir("compare", o.json, o.out);
  const auto params = params_for(o);
  std::vector<Entry> entries;
  std::map<std::string, int> seen;
  for (const auto& p : o.plugins) {
    harness::ReplayOptions ro;
    ro.plugin = p;
    if (auto it = params.find(p); it != params.end()) ro.params_json = it->second;
    Entry e;
    e.label = ++seen[p] > 1 ? fmt::format("{}#{}", p, seen[p]) : p;
    e.result = run_replay("compare", o.json, o.log, ro);
    if (e.result.experiment.empty()) {
      print_error(o.json, "compare", "usage",
                  fmt::format("{}: the log has no truth (a base station's own log): nothing to "
                              "compare against; use `swarmloc replay`",
                              o.log));
      exit_with(kExitUsage);
    }
    e.stats = harness::error_stats(e.result.report.estimates(), e.result.unknown_units);
    if (e.result.has_smoothed)
      e.smoothed = harness::error_stats(e.result.smoothed, e.result.unknown_units);
    entries.push_back(std::move(e));
  }
  json rows = json::array();
  for (const auto& e : entries) rows.push_back(entry_json(e));
  const std::string scenario = entries.front().result.scenario;
  json doc = {{"log", std::filesystem::absolute(o.log).string()},
              {"scenario", scenario},
              {"log_s", entries.front().result.duration_s},
              {"estimators", rows}};
  const std::string text = table(entries);
  if (!o.out.empty()) {
    const std::filesystem::path dir = o.out;
    auto figs = write_error_figure(entries, dir / "compare_error",
                                   fmt::format("{}: position error over time", scenario));
    if (!figs) {
      print_error(o.json, "compare", figs.error());
      exit_with(kExitFailure);
    }
    for (const auto& [name, body] : {std::pair{"compare.json", jsonfmt::dump(doc, 2) + "\n"},
                                     std::pair{"compare.txt", text}}) {
      std::ofstream f(dir / name);
      f << body;
      if (!f) {
        print_error(o.json, "compare", "io",
                    fmt::format("cannot write '{}'", (dir / name).string()));
        exit_with(kExitFailure);
      }
    }
    doc["out"] = std::filesystem::absolute(dir).string();
  }
  if (o.json) {
    print_json(doc);
    return;
  }
  fmt::print("{} ({}, {:.0f} s of log)\n{}", o.log, scenario, entries.front().result.duration_s,
             text);
  if (!o.out.empty())
    fmt::print("figure: {}\n", (std::filesystem::absolute(o.out) / "compare_error.svg").string());
}

}  // namespace

void register_replay(CLI::App& root) {
  auto o = std::make_shared<ReplayCliOptions>();
  auto* cmd = root.add_subcommand(
      "replay", "Run a base station's log again through any estimator, scored as `sim` scores");
  cmd->add_option("--log", o->log, "The log (log.jsonl of `sim --out`, or `base --record FILE`)")
      ->required();
  cmd->add_option("--plugin", o->plugin, "Estimator plugin (default: the one the log ran with)");
  cmd->add_option("--params", o->params,
                  "Estimator parameters as a JSON object (default: the log's, for its plugin)");
  cmd->add_option("--out", o->out,
                  "Directory for report.json, estimates.csv, measurements.csv and the figures");
  cmd->add_flag("--json", o->json, "Print the report.json metrics on stdout");
  cmd->add_flag("--realtime", o->realtime,
                "Pace log time to the wall clock (to watch it with --view)");
  add_view_options(cmd, o->view);
  cmd->callback([o] { replay(*o); });

  auto c = std::make_shared<ReplayCliOptions>();
  auto* cmp = root.add_subcommand(
      "compare", "Replay one log through several estimators and compare them side by side");
  cmp->add_option("--log", c->log, "A log with the truth (log.jsonl of `sim --out`)")->required();
  cmp->add_option("--plugin", c->plugins, "An estimator to compare (give two or more)")->required();
  cmp->add_option("--params-for", c->params_for,
                  "PLUGIN=JSON: that plugin's params (default: the log's for its own plugin, "
                  "else {})");
  cmp->add_option("--out", c->out,
                  "Directory for compare.json, compare.txt and compare_error.svg/.png");
  cmp->add_flag("--json", c->json, "Print the comparison as JSON on stdout");
  cmp->callback([c] { compare(*c); });
}

}  // namespace swarmloc::app
