// The report's figures, after the thesis's: estimates over the truth (Figs. 3.1, 5.3–5.6,
// 5.23), RMSE vs distance per sensor (Figs. 5.7–5.10), the inter-calibration RMSE (Fig. 5.28)
// and the error over time of a moving target or swarm.
#include "report_figures.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>

#include "swarmloc/plot/figure.hpp"

namespace swarmloc::sim {

namespace {

using plot::Anchor;
using plot::Axes;
using plot::Box;
using plot::Canvas;
using plot::LegendEntry;
using plot::Mark;
using plot::Point;
using plot::Range;
using plot::Rgb;
using plot::Stroke;
using plot::Style;

constexpr double kOutlierMm = 304.8;        // one tile: the thesis's outlier threshold (§5.1.2)
constexpr Rgb kCollaborative{214, 39, 40};  // red, as in the thesis figures

// The estimators in order of first appearance, each with its colour: the first unit green,
// the second blue (the thesis's Sensor 1 and 2), collaborative red.
class Palette {
 public:
  explicit Palette(const std::vector<EstimateRecord>& estimates) {
    for (const auto& e : estimates)
      if (std::find(names_.begin(), names_.end(), e.estimator) == names_.end())
        names_.push_back(e.estimator);
  }
  [[nodiscard]] Rgb colour(const std::string& name) const {
    static constexpr Rgb kColours[] = {{44, 160, 44},  {31, 119, 180}, {148, 103, 189},
                                       {255, 127, 14}, {140, 86, 75},  {23, 190, 207}};
    if (name == "collaborative") return kCollaborative;
    std::size_t i = 0, k = 0;
    for (; i < names_.size() && names_[i] != name; ++i)
      if (names_[i] != "collaborative") ++k;
    return kColours[k % std::size(kColours)];
  }
  [[nodiscard]] const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_;
};

double error_mm(const EstimateRecord& e) {
  return geometry::distance(e.estimate, e.truth);
}

// Semi-axes (2σ) and the angle of the major one, of a 2x2 covariance (closed form).
struct Ellipse2 {
  double major = 0, minor = 0, angle = 0;
};
Ellipse2 two_sigma(const std::array<double, 4>& cov) {
  const double a = cov[0], b = 0.5 * (cov[1] + cov[2]), d = cov[3];
  if (!(a >= 0 && d >= 0) || !(a + d > 0)) return {};
  const double tr = 0.5 * (a + d),
               disc = std::sqrt(std::max(0.0, 0.25 * (a - d) * (a - d) + b * b));
  return {2 * std::sqrt(tr + disc), 2 * std::sqrt(std::max(0.0, tr - disc)),
          0.5 * std::atan2(2 * b, a - d)};
}

std::string magnified(double k) {
  return k > 1 ? fmt::format(" ×{:g}", k) : std::string();
}

// ---- estimates over the truth -----------------------------------------------------------------

struct MapInputs {
  const FigureInputs& in;
  const Palette& palette;
  std::string trial;
  std::vector<const EstimateRecord*> estimates;
  std::vector<const UnitMarker*> units;
  const std::vector<Eigen::Vector2d>* path = nullptr;
  bool moving = false;  // a target's truth changes over the trial (tracking, swarm)
};

struct MapLayout {
  int width = 0, height = 0;
  Box box;
  Range x, y;
};

// Spacing between the true positions a figure shows: what a magnified error must stay within.
double truth_spacing(const MapInputs& m, double span) {
  std::vector<Eigen::Vector2d> pts;
  std::set<std::pair<long, long>> seen;
  auto add = [&](const Eigen::Vector2d& q) {
    if (seen.insert({std::lround(q.x()), std::lround(q.y())}).second) pts.push_back(q);
  };
  for (const auto* e : m.estimates) add(e->truth);
  for (const auto* u : m.units) add(u->pose.position());
  double s = std::numeric_limits<double>::max();
  if (pts.size() > 1 && pts.size() <= 400 && !m.moving)
    for (std::size_t i = 0; i < pts.size(); ++i)
      for (std::size_t j = i + 1; j < pts.size(); ++j)
        s = std::min(s, geometry::distance(pts[i], pts[j]));
  else
    s = 0.05 * span;
  return std::clamp(s, 0.02 * span, 0.15 * span);
}

// The data ranges hold every true position, unit, path point and magnified estimate with its
// ellipse; the box keeps the room's aspect (equal scale on both axes).
MapLayout map_layout(const MapInputs& m, double& k) {
  double x0 = std::numeric_limits<double>::max(), x1 = -x0, y0 = x0, y1 = -x0;
  auto grow = [&](const Eigen::Vector2d& q, double r) {
    x0 = std::min(x0, q.x() - r);
    x1 = std::max(x1, q.x() + r);
    y0 = std::min(y0, q.y() - r);
    y1 = std::max(y1, q.y() + r);
  };
  for (const auto* e : m.estimates) grow(e->truth, 0);
  for (const auto* u : m.units) grow(u->pose.position(), 0);
  if (m.path)
    for (const auto& q : *m.path) grow(q, 0);
  const double span = std::max({x1 - x0, y1 - y0, 1000.0});
  k = error_magnification(m.estimates, truth_spacing(m, span));
  for (const auto* e : m.estimates)
    if (error_mm(*e) <= kOutlierMm)
      grow(e->truth + k * (e->estimate - e->truth), k * two_sigma(e->cov).major);
  const double pad = std::max(300.0, 0.05 * span);
  MapLayout l;
  l.x = {x0 - pad, x1 + pad};
  l.y = {y0 - pad, y1 + pad};
  const double bw = 760;
  const double bh = std::clamp(bw * (l.y.hi - l.y.lo) / (l.x.hi - l.x.lo), 340.0, 760.0);
  l.box = {85, 70, bw, bh};
  l.width = static_cast<int>(bw + 85 + 30 + 270);
  l.height = static_cast<int>(bh + 70 + 60);
  return l;
}

// Who measured whom (Fig. 3.1(b)): an arrow from the measuring unit to the measured one, one
// per direction, between units that stand still.
std::vector<LegendEntry> draw_links(Canvas& c, const Axes& ax, const MapInputs& m) {
  if (m.moving) return {};
  std::map<std::string, Eigen::Vector2d> at;
  for (const auto* u : m.units) at[u->id] = u->pose.position();
  std::set<std::pair<std::string, std::string>> pairs;
  for (const auto& r : m.in.measurements)
    if (r.trial == m.trial && at.count(r.from) && at.count(r.to)) pairs.insert({r.from, r.to});
  const Stroke s{{110, 110, 110}, 1.3, 0.9};
  for (const auto& [from, to] : pairs) {
    const Point a = ax.map(at[from].x(), at[from].y()), b = ax.map(at[to].x(), at[to].y());
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    if (len < 30) continue;
    const double ux = (b.x - a.x) / len, uy = (b.y - a.y) / len;
    const double off = pairs.count({to, from}) ? 3.5 : 0.0;  // both ways: two parallel arrows
    const Point p{a.x + 11 * ux - off * uy, a.y + 11 * uy + off * ux};
    const Point q{b.x - 11 * ux - off * uy, b.y - 11 * uy + off * ux};
    plot::draw_arrow(c, p, q, s, 9);
  }
  if (pairs.empty()) return {};
  return {{"i → j: unit i measured ρ, θ to unit j", {Mark::arrow, {110, 110, 110}, 5}}};
}

void draw_units(Canvas& c, const Axes& ax, const MapInputs& m) {
  for (const auto* u : m.units) {
    const Point p = ax.map(u->pose.x_mm, u->pose.y_mm);
    const Point h{p.x + 24 * std::cos(u->pose.phi_rad), p.y - 24 * std::sin(u->pose.phi_rad)};
    plot::draw_arrow(c, p, h, {plot::kBlack, 2.0}, 9);
    plot::draw_mark(c, p, {u->known ? Mark::unit_known : Mark::unit_unknown, plot::kBlack, 7});
    c.text({p.x + 9, p.y - 9}, u->id, 12, Anchor::start, plot::kBlack, false, true);
  }
}

// The true positions: a "+" at each still one, a grey track for each moving target.
void draw_truths(Canvas& c, const Axes& ax, const MapInputs& m) {
  if (m.path) {
    std::vector<Point> pts;
    for (const auto& q : *m.path) pts.push_back(ax.map(q.x(), q.y()));
    c.polyline(pts, {plot::kBlack, 1.5});
    return;
  }
  if (m.moving) {
    std::map<std::string, std::vector<const EstimateRecord*>> by_target;
    for (const auto* e : m.estimates) by_target[e->target].push_back(e);
    for (auto& [id, v] : by_target) {
      std::sort(v.begin(), v.end(), [](auto* a, auto* b) { return a->t < b->t; });
      std::vector<Point> pts;
      for (const auto* e : v) pts.push_back(ax.map(e->truth.x(), e->truth.y()));
      c.polyline(pts, {plot::kGrey, 1.0, 0.6});
    }
    return;
  }
  std::set<std::pair<double, double>> seen;
  for (const auto* e : m.estimates)
    if (seen.insert({e->truth.x(), e->truth.y()}).second)
      plot::draw_mark(c, ax.map(e->truth.x(), e->truth.y()), {Mark::plus, plot::kBlack, 5});
}

// Each estimate at truth + k·(estimate − truth) with its 2σ ellipse scaled by k; an outlier at
// its own place, joined to its truth by a dashed line (Figs. 5.3–5.6). Returns the outliers.
std::size_t draw_estimates(Canvas& c, const Axes& ax, const MapInputs& m, double k) {
  const double px = ax.px_per_unit_x();
  const bool few = m.estimates.size() <= 60;
  const double r = m.estimates.size() > 1500 ? 1.6 : few ? 3.5 : 2.2;
  std::size_t outliers = 0;
  for (const auto* e : m.estimates) {
    const Rgb col = m.palette.colour(e->estimator);
    const Point t = ax.map(e->truth.x(), e->truth.y());
    if (error_mm(*e) > kOutlierMm) {
      ++outliers;
      const Point o = ax.map(e->estimate.x(), e->estimate.y());
      c.line(t, o, {col, 1.0, 0.8, true});
      plot::draw_mark(c, o, {Mark::ring, col, 3.5});
      continue;
    }
    const Eigen::Vector2d q = e->truth + k * (e->estimate - e->truth);
    const Point p = ax.map(q.x(), q.y());
    const auto el = two_sigma(e->cov);
    if (el.major > 0) c.ellipse(p, k * el.major * px, k * el.minor * px, el.angle, {col, 1.0, 0.5});
    if (few) c.line(t, p, {col, 1.0, 0.7});
    c.circle(p, r, col, nullptr);
  }
  return outliers;
}

std::vector<LegendEntry> map_legend(const MapInputs& m, double k, std::size_t outliers) {
  std::vector<LegendEntry> l;
  std::set<std::string> used;
  for (const auto* e : m.estimates) used.insert(e->estimator);
  for (const auto& n : m.palette.names())
    if (used.count(n))
      l.push_back({fmt::format("{} estimate (error{})", n, magnified(k)),
                   {Mark::dot, m.palette.colour(n), 3.5}});
  l.push_back({fmt::format("2σ ellipse{}", magnified(k)), {Mark::ellipse, plot::kGrey, 6}});
  if (m.path)
    l.push_back({"true path", {Mark::line, plot::kBlack, 6}});
  else if (m.moving)
    l.push_back({"true track of each unit", {Mark::line, plot::kGrey, 6}});
  else
    l.push_back({"true position", {Mark::plus, plot::kBlack, 5}});
  if (outliers) {
    l.push_back({fmt::format("outlier (error > {:g} mm), not magnified", kOutlierMm),
                 {Mark::ring, plot::kGrey, 3.5}});
    l.push_back({"from an outlier to its true position", {Mark::dashed_line, plot::kGrey, 6}});
  }
  bool known = false, unknown = false;
  for (const auto* u : m.units) (u->known ? known : unknown) = true;
  const std::string when = m.moving ? " at the start" : "";
  if (known) l.push_back({"known unit, heading" + when, {Mark::unit_known, plot::kBlack, 6}});
  if (unknown)
    l.push_back({"estimated unit, true pose" + when, {Mark::unit_unknown, plot::kBlack, 6}});
  return l;
}

hal::Status write_map(const MapInputs& m, const std::filesystem::path& stem,
                      std::vector<std::filesystem::path>& out) {
  double k = 1;
  const MapLayout l = map_layout(m, k);
  const std::string title = fmt::format("{} {}: estimates vs truth", m.in.scenario, m.trial);
  const std::string note =
      k > 1 ? fmt::format(
                  "errors and 2σ ellipses magnified ×{:g}: each estimate is drawn at truth + "
                  "{:g}·(estimate − truth)",
                  k, k)
            : "errors and 2σ ellipses to scale (×1)";
  // Wide enough for the legend's longest row (a long estimator name, the outlier entry).
  const auto n_outliers = static_cast<std::size_t>(
      std::count_if(m.estimates.begin(), m.estimates.end(),
                    [](const auto* e) { return error_mm(*e) > kOutlierMm; }));
  const int width =
      std::max(l.width, static_cast<int>(l.box.x + l.box.w + 18 +
                                         plot::legend_width(map_legend(m, k, n_outliers)) + 12));
  SWARMLOC_TRY_ASSIGN(
      auto files, plot::write_figure(stem, width, l.height, [&](Canvas& c) {
        const Axes ax(l.box, l.x, l.y, true);
        c.text({ax.box().x, 24}, title, 15, Anchor::start, plot::kBlack, false, true);
        c.text({ax.box().x, 46}, note, 13, Anchor::start, {160, 20, 20});
        ax.frame(c, "", "x (mm)", "y (mm)");
        ax.clip(c);
        draw_truths(c, ax, m);
        auto legend = draw_links(c, ax, m);
        const std::size_t outliers = draw_estimates(c, ax, m, k);
        draw_units(c, ax, m);
        c.unclip();
        auto entries = map_legend(m, k, outliers);
        entries.insert(entries.end(), legend.begin(), legend.end());
        plot::draw_legend(c, ax.box().x + ax.box().w + 18, ax.box().y, entries);
      }));
  out.insert(out.end(), files.begin(), files.end());
  return {};
}

// ---- RMSE vs distance, one panel per sensor (Figs. 5.7–5.10) --------------------------------

void draw_bounds(Canvas& c, const Axes& ax, const std::vector<double>& pcts) {
  const Stroke s{{130, 130, 130}, 1.0, 1.0, true};
  for (double pct : pcts) {
    const double xe = std::min(ax.x().hi, ax.y().hi / (pct / 100));
    const Point a = ax.map(0, 0), b = ax.map(xe, xe * pct / 100);
    c.line(a, b, s);
    c.text({b.x - 4, b.y + (xe < ax.x().hi ? 14 : -5)}, fmt::format("{:g} %", pct), 11, Anchor::end,
           {90, 90, 90});
  }
}

struct RmsePoint {
  double x = 0, rmse = 0;
  std::string series;
};

// One panel: points, values above the top drawn as triangles on the top edge.
std::size_t draw_rmse_points(Canvas& c, const Axes& ax, const std::vector<RmsePoint>& pts,
                             const Palette& palette) {
  std::size_t above = 0;
  for (const auto& p : pts) {
    const Rgb col = palette.colour(p.series);
    const Mark mark = p.series == "collaborative" ? Mark::square : Mark::dot;
    if (p.rmse > ax.y().hi) {
      ++above;
      plot::draw_mark(c, ax.map(p.x, ax.y().hi), {Mark::triangle_up, col, 4.5});
    } else {
      plot::draw_mark(c, ax.map(p.x, p.rmse), {mark, col, 3.2});
    }
  }
  return above;
}

hal::Status write_rmse_panels(const FigureInputs& in, const Palette& palette,
                              const std::string& trial, const std::vector<GroupRmse>& rmse,
                              const std::filesystem::path& stem,
                              std::vector<std::filesystem::path>& out) {
  std::map<std::string, Eigen::Vector2d> unit_at, group_truth;
  for (const auto& u : in.markers)
    if (u.trial == trial) unit_at[u.id] = u.pose.position();
  for (const auto& e : in.estimates)
    if (e.trial == trial) group_truth.emplace(e.group, e.truth);
  std::vector<std::string> sensors;
  for (const auto& n : palette.names())
    if (unit_at.count(n)) sensors.push_back(n);
  if (sensors.empty()) return {};
  struct Panel {
    std::string sensor;
    std::vector<RmsePoint> pts;
  };
  std::vector<Panel> panels;
  double xmax = 1000;
  for (const auto& s : sensors) {
    Panel p{s, {}};
    for (const auto& g : rmse) {
      if (g.trial != trial || g.n < 2) continue;
      if (g.estimator != s && unit_at.count(g.estimator)) continue;  // another unit's own
      const double d = geometry::distance(group_truth[g.group], unit_at[s]);
      p.pts.push_back({d, g.rmse_mm, g.estimator});
      xmax = std::max(xmax, d);
    }
    panels.push_back(std::move(p));
  }
  const Range xr{0, plot::nice_range(0, xmax).second}, yr{0, 200};  // the thesis's zoom
  const double ph = 300, top = 60, gap = 95;
  const int height = static_cast<int>(top + panels.size() * (ph + gap));
  SWARMLOC_TRY_ASSIGN(
      auto files, plot::write_figure(stem, 1060, height, [&](Canvas& c) {
        c.text({85, 26},
               fmt::format("{} {}: position RMSE vs distance to each sensor", in.scenario, trial),
               15, Anchor::start, plot::kBlack, false, true);
        for (std::size_t i = 0; i < panels.size(); ++i) {
          const Axes ax({85, top + i * (ph + gap), 680, ph}, xr, yr);
          const auto& p = panels[i];
          ax.frame(c,
                   fmt::format("({}) {}: its own estimates and the collaborative ones",
                               static_cast<char>('a' + i), p.sensor),
                   fmt::format("distance from {} to the landmark's true position (mm)", p.sensor),
                   "position RMSE (mm)");
          ax.clip(c);
          draw_bounds(c, ax, {0.25, 0.5, 0.75, 1.0});
          c.unclip();
          const std::size_t above = draw_rmse_points(c, ax, p.pts, palette);
          std::vector<LegendEntry> l;
          std::set<std::string> series;
          for (const auto& q : p.pts) series.insert(q.series);
          for (const auto& n : palette.names())
            if (series.count(n))
              l.push_back(
                  {n == "collaborative" ? "collaborative (both sensors)"
                                        : fmt::format("{} alone", n),
                   {n == "collaborative" ? Mark::square : Mark::dot, palette.colour(n), 3.5}});
          l.push_back({"0.25, 0.5, 0.75, 1 % of distance", {Mark::dashed_line, plot::kGrey, 6}});
          if (above)
            l.push_back({fmt::format("{} RMSE above 200 mm (at the top)", above),
                         {Mark::triangle_up, plot::kGrey, 4.5}});
          plot::draw_legend(c, ax.box().x + ax.box().w + 15, ax.box().y, l);
        }
      }));
  out.insert(out.end(), files.begin(), files.end());
  return {};
}

// ---- Fig. 5.28: inter-calibration RMSE vs distance, by number of measurements ---------------

hal::Status write_intercal_rmse(const FigureInputs& in, const std::filesystem::path& stem,
                                std::vector<std::filesystem::path>& out) {
  std::map<std::string, std::vector<RmsePoint>> by_n;  // "N=50" -> points
  std::vector<std::string> order;
  double xmax = 1000, ymax = 10;
  for (const auto& r : in.table) {
    const auto at = r.trial.rfind(' ');
    const std::string n = at == std::string::npos ? "all" : r.trial.substr(at + 1);
    if (!by_n.count(n)) order.push_back(n);
    by_n[n].push_back({r.distance_mm, r.position_rmse_mm, n});
    xmax = std::max(xmax, r.distance_mm);
    ymax = std::max(ymax, r.position_rmse_mm);
  }
  if (order.empty()) return {};
  std::vector<EstimateRecord> fake;  // the palette's order: one record per N
  for (const auto& n : order) {
    fake.emplace_back();
    fake.back().estimator = n;
  }
  const Palette palette(fake);
  const Range xr{0, plot::nice_range(0, xmax * 1.05).second},
      yr{0, plot::nice_range(0, ymax * 1.1).second};
  SWARMLOC_TRY_ASSIGN(
      auto files, plot::write_figure(stem, 1000, 470, [&](Canvas& c) {
        const Axes ax({85, 60, 640, 340}, xr, yr);
        ax.frame(c, fmt::format("{}: inter-calibrated position RMSE vs distance", in.scenario),
                 "distance between the units (mm)", "position RMSE (mm)");
        ax.clip(c);
        draw_bounds(c, ax, {0.5, 1.0});
        c.unclip();
        std::vector<LegendEntry> l;
        for (const auto& n : order) {
          draw_rmse_points(c, ax, by_n[n], palette);
          const std::string count = n.substr(n.find('=') + 1);
          l.push_back({fmt::format("{} measurement{} per estimate", count, count == "1" ? "" : "s"),
                       {Mark::dot, palette.colour(n), 3.5}});
        }
        l.push_back({"0.5 and 1 % of distance", {Mark::dashed_line, plot::kGrey, 6}});
        plot::draw_legend(c, ax.box().x + ax.box().w + 15, ax.box().y, l);
      }));
  out.insert(out.end(), files.begin(), files.end());
  return {};
}

// ---- error over time ------------------------------------------------------------------------

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// A swarm: each unit's error (grey), the median and 90th percentile over units at each
// scoring time; a tracked target: each estimator's errors as dots.
hal::Status write_error_over_time(const MapInputs& m, const std::filesystem::path& stem,
                                  std::vector<std::filesystem::path>& out) {
  std::vector<double> all;
  double tmax = 1;
  for (const auto* e : m.estimates) {
    all.push_back(error_mm(*e));
    tmax = std::max(tmax, e->t);
  }
  if (all.empty()) return {};
  const double ytop = plot::nice_range(0, std::max(10.0, quantile(all, 0.98) * 1.1)).second;
  const Range xr{0, plot::nice_range(0, tmax).second}, yr{0, ytop};
  const bool swarm = !m.path;
  std::map<std::string, std::vector<const EstimateRecord*>> by_target;
  std::map<double, std::vector<double>> by_time;
  for (const auto* e : m.estimates) {
    by_target[e->target].push_back(e);
    by_time[e->t].push_back(error_mm(*e));
  }
  const std::size_t above = static_cast<std::size_t>(
      std::count_if(all.begin(), all.end(), [&](double v) { return v > ytop; }));
  const LegendEntry clipped{
      fmt::format("{} of {} errors above {:g} mm: at the top edge", above, all.size(), ytop),
      {Mark::line, plot::kWhite, 1}};
  // Wide enough for the longest legend row beside the 660 px plot (the clipped note can be).
  const int width =
      std::max(1040, static_cast<int>(85 + 660 + 15 + plot::legend_width({clipped}) + 20));
  SWARMLOC_TRY_ASSIGN(
      auto files, plot::write_figure(stem, width, 470, [&](Canvas& c) {
        const Axes ax({85, 60, 660, 340}, xr, yr);
        ax.frame(c, fmt::format("{} {}: position error over time", m.in.scenario, m.trial),
                 "time (s)", "position error (mm)");
        std::vector<LegendEntry> l;
        ax.clip(c);
        if (swarm) {
          for (auto& [id, v] : by_target) {
            std::sort(v.begin(), v.end(), [](auto* a, auto* b) { return a->t < b->t; });
            std::vector<Point> pts;
            for (const auto* e : v) pts.push_back(ax.map(e->t, error_mm(*e)));
            c.polyline(pts, {plot::kLightGrey, 1.0});
          }
          std::vector<Point> med, p90;
          for (const auto& [t, v] : by_time) {
            med.push_back(ax.map(t, quantile(v, 0.5)));
            p90.push_back(ax.map(t, quantile(v, 0.9)));
          }
          c.polyline(p90, {kCollaborative, 1.5, 1.0, true});
          c.polyline(med, {kCollaborative, 2.5});
          l = {{"each estimated unit", {Mark::line, plot::kLightGrey, 6}},
               {"median over the units", {Mark::line, kCollaborative, 6}},
               {"90th percentile", {Mark::dashed_line, kCollaborative, 6}}};
        } else {
          for (const auto* e : m.estimates)
            c.circle(ax.map(e->t, std::min(error_mm(*e), ytop)), 1.6,
                     m.palette.colour(e->estimator), nullptr);
          std::set<std::string> used;
          for (const auto* e : m.estimates) used.insert(e->estimator);
          for (const auto& n : m.palette.names())
            if (used.count(n))
              l.push_back({fmt::format("{} estimate", n), {Mark::dot, m.palette.colour(n), 3}});
        }
        c.unclip();
        if (above) l.push_back(clipped);
        plot::draw_legend(c, ax.box().x + ax.box().w + 15, ax.box().y, l);
      }));
  out.insert(out.end(), files.begin(), files.end());
  return {};
}

}  // namespace

double error_magnification(const std::vector<const EstimateRecord*>& estimates, double spacing_mm) {
  std::vector<double> sizes;
  for (const auto* e : estimates) {
    if (error_mm(*e) > kOutlierMm) continue;
    sizes.push_back(std::max(error_mm(*e), two_sigma(e->cov).major));
  }
  if (sizes.empty()) return 1.0;
  const double typical = quantile(sizes, 0.9);
  if (!(typical > 0)) return 1.0;
  return plot::round_factor_at_most(0.45 * spacing_mm / typical);
}

hal::Status write_figures(const FigureInputs& in, const std::filesystem::path& dir,
                          std::vector<std::filesystem::path>& out) {
  std::set<std::string> trials;
  for (const auto& e : in.estimates) trials.insert(e.trial);
  const Palette palette(in.estimates);
  const auto rmse = group_rmse(in.estimates);
  for (const auto& trial : trials) {
    MapInputs m{in, palette, trial, {}, {}, nullptr, false};
    // A group is what repeats: a grid position or a unit (one target each), or a scoring
    // time of the swarm (every unit in it, each somewhere else the next time).
    std::map<std::string, std::string> target_of_group;
    for (const auto& e : in.estimates) {
      if (e.trial != trial) continue;
      m.estimates.push_back(&e);
      const auto [it, fresh] = target_of_group.emplace(e.group, e.target);
      if (!fresh && it->second != e.target) m.moving = true;
    }
    for (const auto& u : in.markers)
      if (u.trial == trial) m.units.push_back(&u);
    if (const auto p = in.paths.find(trial); p != in.paths.end()) m.path = &p->second;
    if (m.path) m.moving = true;
    const std::string stem = m.path ? "tracking_" : "estimates_";
    SWARMLOC_TRY(write_map(m, dir / (stem + trial), out));
    if (m.moving) {
      SWARMLOC_TRY(write_error_over_time(m, dir / ("error_" + trial), out));
    } else {
      SWARMLOC_TRY(write_rmse_panels(in, palette, trial, rmse, dir / ("rmse_" + trial), out));
    }
  }
  if (!in.table.empty()) SWARMLOC_TRY(write_intercal_rmse(in, dir / "rmse_inter_calibration", out));
  return {};
}

}  // namespace swarmloc::sim
