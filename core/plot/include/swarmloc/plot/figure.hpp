// Figures drawn once and written twice: as SVG (our own writer: text stays text, so a test or
// a reader can search a figure's legend and labels) and as PNG (cairo's image surface: real
// fonts with σ and ×, dashes, transparency, anti-aliasing, no display needed). Axes get
// round 1-2-5 ticks, a label clear of the tick labels, and a legend for every mark.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::plot {

// ---- ticks ----------------------------------------------------------------------------------

// The 1-2-5 step (1, 2, 5 × 10^k) that cuts `span` into about `target` intervals.
[[nodiscard]] double nice_step(double span, int target = 6);
// Multiples of nice_step(hi − lo) inside [lo, hi] (computed as k·step: no rounding drift).
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int target = 6);
// [lo, hi] widened outwards to the nearest ticks (a degenerate range is widened first).
[[nodiscard]] std::pair<double, double> nice_range(double lo, double hi, int target = 6);
// A tick's text with the decimals its step needs ("0.005", "2000", "-1.5"), never "-0".
[[nodiscard]] std::string tick_label(double value, double step);
// The largest 1-2-5 number <= x, at least 1 (a magnification factor a reader can take in).
[[nodiscard]] double round_factor_at_most(double x);

// ---- drawing --------------------------------------------------------------------------------

struct Rgb {
  int r = 0, g = 0, b = 0;
};
inline constexpr Rgb kBlack{0, 0, 0}, kGrey{120, 120, 120}, kLightGrey{200, 200, 200},
    kGrid{230, 230, 230}, kWhite{255, 255, 255};

struct Point {
  double x = 0, y = 0;
};

struct Stroke {
  Rgb colour = kBlack;
  double width = 1.0;
  double alpha = 1.0;
  bool dashed = false;
};

enum class Anchor { start, middle, end };

// Pixel coordinates, y down. Implemented by the SVG writer and the cairo PNG surface.
class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void polyline(const std::vector<Point>& pts, const Stroke& s) = 0;
  // A closed shape; fill drawn under the stroke (no stroke when stroke is null).
  virtual void polygon(const std::vector<Point>& pts, std::optional<Rgb> fill, double fill_alpha,
                       const Stroke* stroke) = 0;
  virtual void circle(Point c, double r, std::optional<Rgb> fill, const Stroke* stroke) = 0;
  // Semi-axes rx, ry in pixels, rx rotated by angle_rad counter-clockwise on the page.
  virtual void ellipse(Point c, double rx, double ry, double angle_rad, const Stroke& s) = 0;
  virtual void text(Point p, const std::string& s, double size, Anchor a, Rgb colour = kBlack,
                    bool rotated = false, bool bold = false) = 0;
  // Marks drawn between clip() and unclip() are cut at the rectangle.
  virtual void clip(double x, double y, double w, double h) = 0;
  virtual void unclip() = 0;
  // A named group (the SVG gets <g class="name">; the PNG ignores it).
  virtual void begin_group(const std::string& name) = 0;
  virtual void end_group() = 0;

  void line(Point a, Point b, const Stroke& s) { polyline({a, b}, s); }
  // Text width in pixels with the figures' font (measured with cairo for both outputs).
  [[nodiscard]] static double text_width(const std::string& s, double size, bool bold = false);
};

// ---- axes, legends --------------------------------------------------------------------------

enum class Mark {
  dot,          // filled circle
  ring,         // hollow circle
  plus,         // "+"
  cross,        // "×"
  triangle_up,  // filled triangle
  square,       // filled square
  line,         // a line segment
  dashed_line,
  ellipse,  // a hollow ellipse
  arrow,    // a line with a head
  unit_known,
  unit_unknown,
};

struct Style {
  Mark mark = Mark::dot;
  Rgb colour = kBlack;
  double size = 3.0;  // radius / half width in pixels
  double alpha = 1.0;
};

struct LegendEntry {
  std::string label;
  Style style;
};

// Draws one mark centred at p (a line mark spans ±2·size horizontally).
void draw_mark(Canvas& c, Point p, const Style& s);
// An arrow from a to b with its head at b.
void draw_arrow(Canvas& c, Point a, Point b, const Stroke& s, double head = 8.0);

struct Box {
  double x = 0, y = 0, w = 0, h = 0;  // pixels, top left corner
};

struct Range {
  double lo = 0, hi = 1;
};

// A data rectangle mapped onto a pixel box. With equal_scale, the ranges widen (about their
// centres) until one millimetre is as long on both axes (maps).
class Axes {
 public:
  Axes(Box box, Range x, Range y, bool equal_scale = false);

  [[nodiscard]] Point map(double x, double y) const;
  [[nodiscard]] double px_per_unit_x() const { return box_.w / (x_.hi - x_.lo); }
  [[nodiscard]] double px_per_unit_y() const { return box_.h / (y_.hi - y_.lo); }
  [[nodiscard]] const Box& box() const { return box_; }
  [[nodiscard]] Range x() const { return x_; }
  [[nodiscard]] Range y() const { return y_; }
  [[nodiscard]] bool contains(double x, double y) const {
    return x >= x_.lo && x <= x_.hi && y >= y_.lo && y <= y_.hi;
  }

  // Grid, ticks at 1-2-5 steps with their labels, the frame, the axis labels (the y label
  // placed left of the widest tick label) and the title above the box.
  void frame(Canvas& c, const std::string& title, const std::string& xlabel,
             const std::string& ylabel) const;
  void clip(Canvas& c) const { c.clip(box_.x, box_.y, box_.w, box_.h); }

 private:
  Box box_;
  Range x_, y_;
};

// A legend box with one row per entry, top left at (x, y); returns its height. Drawn in a
// group named "legend" (each label is an SVG <text> inside <g class="legend">).
double draw_legend(Canvas& c, double x, double y, const std::vector<LegendEntry>& entries,
                   double width = 0);
// The width a legend of these entries needs.
[[nodiscard]] double legend_width(const std::vector<LegendEntry>& entries);

// ---- output ---------------------------------------------------------------------------------

using Draw = std::function<void(Canvas&)>;

// The figure as SVG text.
[[nodiscard]] std::string render_svg(int width, int height, const Draw& draw);
// Writes <stem>.svg and <stem>.png (the PNG at twice the pixel size, for print); returns the
// files written. Errors name the file.
[[nodiscard]] hal::Result<std::vector<std::filesystem::path>> write_figure(
    const std::filesystem::path& stem, int width, int height, const Draw& draw);
// One file, its extension (.svg or .png) choosing the format.
[[nodiscard]] hal::Status write_figure_file(const std::filesystem::path& path, int width,
                                            int height, const Draw& draw);

}  // namespace swarmloc::plot
