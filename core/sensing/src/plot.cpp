// The characterization figure: (a) readings vs truth as box plots with the fitted line
// (thesis Fig. 3.15), (b) σ vs true distance (Fig. 3.16). Drawn once with core/plot, written
// as SVG or PNG.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "swarmloc/plot/figure.hpp"
#include "swarmloc/sensing/lidar_characterization.hpp"

namespace swarmloc::sensing {

namespace {

using plot::Axes;
using plot::Canvas;
using plot::Mark;
using plot::Rgb;

constexpr Rgb kBlue{31, 119, 180}, kBoxFill{198, 219, 239}, kRed{214, 39, 40};
constexpr int kWidth = 1200, kHeight = 520;

void draw_boxes(Canvas& c, const Axes& ax, const Characterization& ch) {
  const double half = std::clamp(
      ax.box().w / std::max<double>(static_cast<double>(ch.distances.size()), 1) * 0.3, 2.0, 12.0);
  for (const auto& d : ch.distances) {
    if (d.n == 0) continue;
    const double x = ax.map(d.true_mm, 0).x;
    c.line({x, ax.map(0, d.min_cm).y}, {x, ax.map(0, d.max_cm).y}, {plot::kGrey});
    const double top = ax.map(0, d.q3_cm).y, bottom = std::max(top + 1, ax.map(0, d.q1_cm).y);
    const plot::Stroke edge{kBlue};
    c.polygon({{x - half, top}, {x + half, top}, {x + half, bottom}, {x - half, bottom}}, kBoxFill,
              1.0, &edge);
    const double med = ax.map(0, d.median_cm).y;
    c.line({x - half, med}, {x + half, med}, {kBlue, 2});
  }
}

void draw(Canvas& c, const Characterization& ch) {
  double dmax = 0, rmax = 0, smax = 0;
  for (const auto& d : ch.distances) {
    dmax = std::max(dmax, d.true_mm);
    if (d.n) rmax = std::max(rmax, d.max_cm);
    smax = std::max(smax, d.sd_cm);
  }
  const double xr = plot::nice_range(0, dmax * 1.02).second;
  const double yr = plot::nice_range(0, std::max(rmax, ch.model.reading_cm(xr)) * 1.02).second;
  const double sr = plot::nice_range(0, std::max(smax, 0.5) * 1.1).second;

  // (a) readings vs truth: box plots and the fitted line
  const Axes a({85, 60, 420, 380}, {0, xr}, {0, yr});
  const std::string unit = ch.model.unit.empty() ? "characterization" : ch.model.unit;
  a.frame(c,
          fmt::format("(a) LiDAR {}: f(x) = {:.4f}x {} {:.4f}", unit, ch.model.k,
                      ch.model.b < 0 ? '-' : '+', std::fabs(ch.model.b)),
          "true distance d (mm)", "reading d_M (cm)");
  a.clip(c);
  draw_boxes(c, a, ch);
  c.line(a.map(0, ch.model.reading_cm(0)), a.map(xr, ch.model.reading_cm(xr)), {kRed, 1.5});
  c.unclip();
  plot::draw_legend(c, 95, 70,
                    {{"readings: quartile box, median, min-max", {Mark::square, kBoxFill, 5}},
                     {"least-squares fit f(x)", {Mark::line, kRed, 6}}});

  // (b) σ vs distance
  const Axes b({690, 60, 420, 380}, {0, xr}, {0, sr});
  b.frame(c, "(b) standard deviation of the readings", "true distance d (mm)", "σ (cm)");
  std::vector<plot::Point> pts;
  for (const auto& d : ch.distances)
    if (d.n >= 2) pts.push_back(b.map(d.true_mm, d.sd_cm));
  c.polyline(pts, {kBlue, 1.5});
  for (const auto& p : pts) c.circle(p, 3, kBlue, nullptr);
  plot::draw_legend(c, 700, 70, {{"σ of the readings at a distance", {Mark::dot, kBlue, 3}}});
}

}  // namespace

std::string characterization_svg(const Characterization& c) {
  return plot::render_svg(kWidth, kHeight, [&](Canvas& canvas) { draw(canvas, c); });
}

hal::Status write_characterization_plot(const Characterization& c,
                                        const std::filesystem::path& path) {
  return plot::write_figure_file(path, kWidth, kHeight, [&](Canvas& canvas) { draw(canvas, c); });
}

}  // namespace swarmloc::sensing
