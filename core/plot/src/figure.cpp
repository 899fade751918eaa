#include "swarmloc/plot/figure.hpp"

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <memory>
#include <numbers>
#include <sstream>

namespace swarmloc::plot {

// ---- ticks ----------------------------------------------------------------------------------

double nice_step(double span, int target) {
  span = std::abs(span);
  if (!(span > 0) || !std::isfinite(span)) return 1.0;
  const double raw = span / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  // The step nearest the raw one (in ratio), so the count stays near `target`.
  double best = p;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (std::abs(std::log(m * p / raw)) < std::abs(std::log(best / raw))) best = m * p;
  return best;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (hi < lo) std::swap(lo, hi);
  const double step = nice_step(hi - lo, target);
  const double eps = step * 1e-9;
  std::vector<double> ticks;
  for (auto k = static_cast<long long>(std::ceil((lo - eps) / step)); k * step <= hi + eps; ++k)
    ticks.push_back(std::abs(k) == 0 ? 0.0 : static_cast<double>(k) * step);
  return ticks;
}

std::pair<double, double> nice_range(double lo, double hi, int target) {
  if (hi < lo) std::swap(lo, hi);
  if (!(hi - lo > 0)) {
    const double half = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= half;
    hi += half;
  }
  const double step = nice_step(hi - lo, target);
  const double eps = step * 1e-9;
  return {std::floor((lo + eps) / step) * step, std::ceil((hi - eps) / step) * step};
}

std::string tick_label(double value, double step) {
  const int decimals =
      step > 0 ? std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9))) : 0;
  std::string s = fmt::format("{:.{}f}", value, decimals);
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);
  return s;
}

double round_factor_at_most(double x) {
  if (!(x >= 1) || !std::isfinite(x)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  double best = p;
  for (double m : {1.0, 2.0, 5.0})
    if (m * p <= x * (1 + 1e-12)) best = m * p;
  return best;
}

// ---- text measurement -----------------------------------------------------------------------

namespace {

constexpr const char* kFont = "DejaVu Sans";

void select_font(cairo_t* cr, double size, bool bold) {
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

}  // namespace

double Canvas::text_width(const std::string& s, double size, bool bold) {
  // One scratch context per thread: figures may be written from worker threads.
  thread_local struct Scratch {
    cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1);
    cairo_t* cr = cairo_create(surface);
    ~Scratch() {
      cairo_destroy(cr);
      cairo_surface_destroy(surface);
    }
  } scratch;
  select_font(scratch.cr, size, bold);
  cairo_text_extents_t ext;
  cairo_text_extents(scratch.cr, s.c_str(), &ext);
  return ext.x_advance;
}

// ---- SVG ------------------------------------------------------------------------------------

namespace {

std::string hex(Rgb c) {
  return fmt::format("#{:02x}{:02x}{:02x}", c.r, c.g, c.b);
}

std::string escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '<')
      out += "&lt;";
    else if (ch == '>')
      out += "&gt;";
    else if (ch == '&')
      out += "&amp;";
    else if (ch == '"')
      out += "&quot;";
    else
      out += ch;
  }
  return out;
}

std::string stroke_attrs(const Stroke& s) {
  std::string a = fmt::format(" stroke=\"{}\" stroke-width=\"{:g}\"", hex(s.colour), s.width);
  if (s.alpha < 1) a += fmt::format(" stroke-opacity=\"{:.2f}\"", s.alpha);
  if (s.dashed) a += fmt::format(" stroke-dasharray=\"{:g} {:g}\"", 4 * s.width, 3 * s.width);
  return a;
}

class SvgCanvas final : public Canvas {
 public:
  SvgCanvas(int w, int h) {
    out_ << fmt::format(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
        "viewBox=\"0 0 {0} {1}\" font-family=\"{2}, sans-serif\">\n"
        "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
        w, h, kFont);
  }
  void polyline(const std::vector<Point>& pts, const Stroke& s) override {
    if (pts.size() < 2) return;
    out_ << "<polyline points=\"";
    for (const auto& p : pts) out_ << fmt::format("{:.1f},{:.1f} ", p.x, p.y);
    out_ << "\" fill=\"none\"" << stroke_attrs(s) << " stroke-linejoin=\"round\"/>\n";
  }
  void polygon(const std::vector<Point>& pts, std::optional<Rgb> fill, double fill_alpha,
               const Stroke* stroke) override {
    out_ << "<polygon points=\"";
    for (const auto& p : pts) out_ << fmt::format("{:.1f},{:.1f} ", p.x, p.y);
    out_ << "\" fill=\"" << (fill ? hex(*fill) : "none") << "\"";
    if (fill && fill_alpha < 1) out_ << fmt::format(" fill-opacity=\"{:.2f}\"", fill_alpha);
    out_ << (stroke ? stroke_attrs(*stroke) : std::string()) << "/>\n";
  }
  void circle(Point c, double r, std::optional<Rgb> fill, const Stroke* stroke) override {
    out_ << fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{:g}\" fill=\"{}\"", c.x, c.y, r,
                        fill ? hex(*fill) : "none")
         << (stroke ? stroke_attrs(*stroke) : std::string()) << "/>\n";
  }
  void ellipse(Point c, double rx, double ry, double angle_rad, const Stroke& s) override {
    out_ << fmt::format(
                "<ellipse cx=\"{0:.1f}\" cy=\"{1:.1f}\" rx=\"{2:.2f}\" ry=\"{3:.2f}\" "
                "transform=\"rotate({4:.2f} {0:.1f} {1:.1f})\" fill=\"none\"",
                c.x, c.y, rx, ry, -angle_rad * 180 / std::numbers::pi)
         << stroke_attrs(s) << "/>\n";
  }
  void text(Point p, const std::string& s, double size, Anchor a, Rgb colour, bool rotated,
            bool bold) override {
    static constexpr const char* kAnchors[] = {"start", "middle", "end"};
    out_ << fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"{:g}\" text-anchor=\"{}\"",
                        p.x, p.y, size, kAnchors[static_cast<int>(a)]);
    if (colour.r || colour.g || colour.b) out_ << " fill=\"" << hex(colour) << "\"";
    if (bold) out_ << " font-weight=\"bold\"";
    if (rotated) out_ << fmt::format(" transform=\"rotate(-90 {:.1f} {:.1f})\"", p.x, p.y);
    out_ << ">" << escape(s) << "</text>\n";
  }
  void clip(double x, double y, double w, double h) override {
    const int id = ++clips_;
    out_ << fmt::format(
        "<clipPath id=\"clip{0}\"><rect x=\"{1:.1f}\" y=\"{2:.1f}\" width=\"{3:.1f}\" "
        "height=\"{4:.1f}\"/></clipPath>\n<g clip-path=\"url(#clip{0})\">\n",
        id, x, y, w, h);
  }
  void unclip() override { out_ << "</g>\n"; }
  void begin_group(const std::string& name) override {
    out_ << "<g class=\"" << escape(name) << "\">\n";
  }
  void end_group() override { out_ << "</g>\n"; }
  std::string finish() {
    out_ << "</svg>\n";
    return out_.str();
  }

 private:
  std::ostringstream out_;
  int clips_ = 0;
};

// ---- cairo (PNG) ----------------------------------------------------------------------------

class CairoCanvas final : public Canvas {
 public:
  explicit CairoCanvas(cairo_t* cr) : cr_(cr) {}
  void polyline(const std::vector<Point>& pts, const Stroke& s) override {
    if (pts.size() < 2) return;
    path(pts);
    apply(s);
    cairo_stroke(cr_);
  }
  void polygon(const std::vector<Point>& pts, std::optional<Rgb> fill, double fill_alpha,
               const Stroke* stroke) override {
    path(pts);
    cairo_close_path(cr_);
    finish_shape(fill, fill_alpha, stroke);
  }
  void circle(Point c, double r, std::optional<Rgb> fill, const Stroke* stroke) override {
    cairo_new_path(cr_);
    cairo_arc(cr_, c.x, c.y, r, 0, 2 * std::numbers::pi);
    finish_shape(fill, 1.0, stroke);
  }
  void ellipse(Point c, double rx, double ry, double angle_rad, const Stroke& s) override {
    if (!(rx > 0) || !(ry > 0)) return;
    cairo_save(cr_);
    cairo_new_path(cr_);
    cairo_translate(cr_, c.x, c.y);
    cairo_rotate(cr_, -angle_rad);
    cairo_scale(cr_, rx, ry);
    cairo_arc(cr_, 0, 0, 1, 0, 2 * std::numbers::pi);
    cairo_restore(cr_);  // the stroke width is in page units, not the ellipse's
    apply(s);
    cairo_stroke(cr_);
  }
  void text(Point p, const std::string& s, double size, Anchor a, Rgb colour, bool rotated,
            bool bold) override {
    select_font(cr_, size, bold);
    cairo_text_extents_t ext;
    cairo_text_extents(cr_, s.c_str(), &ext);
    const double dx = a == Anchor::start    ? 0
                      : a == Anchor::middle ? ext.x_advance / 2
                                            : ext.x_advance;
    cairo_save(cr_);
    cairo_translate(cr_, p.x, p.y);
    if (rotated) cairo_rotate(cr_, -std::numbers::pi / 2);
    cairo_move_to(cr_, -dx, 0);
    cairo_set_source_rgb(cr_, colour.r / 255.0, colour.g / 255.0, colour.b / 255.0);
    cairo_show_text(cr_, s.c_str());
    cairo_restore(cr_);
  }
  void clip(double x, double y, double w, double h) override {
    cairo_save(cr_);
    cairo_rectangle(cr_, x, y, w, h);
    cairo_clip(cr_);
  }
  void unclip() override { cairo_restore(cr_); }
  void begin_group(const std::string&) override {}
  void end_group() override {}

 private:
  void path(const std::vector<Point>& pts) {
    cairo_new_path(cr_);
    cairo_move_to(cr_, pts[0].x, pts[0].y);
    for (std::size_t i = 1; i < pts.size(); ++i) cairo_line_to(cr_, pts[i].x, pts[i].y);
  }
  void apply(const Stroke& s) {
    cairo_set_source_rgba(cr_, s.colour.r / 255.0, s.colour.g / 255.0, s.colour.b / 255.0, s.alpha);
    cairo_set_line_width(cr_, s.width);
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
    if (s.dashed) {
      const double d[] = {4 * s.width, 3 * s.width};
      cairo_set_dash(cr_, d, 2, 0);
    } else {
      cairo_set_dash(cr_, nullptr, 0, 0);
    }
  }
  void finish_shape(std::optional<Rgb> fill, double fill_alpha, const Stroke* stroke) {
    if (fill) {
      cairo_set_source_rgba(cr_, fill->r / 255.0, fill->g / 255.0, fill->b / 255.0, fill_alpha);
      if (stroke)
        cairo_fill_preserve(cr_);
      else
        cairo_fill(cr_);
    }
    if (stroke) {
      apply(*stroke);
      cairo_stroke(cr_);
    }
    cairo_new_path(cr_);
  }

  cairo_t* cr_;
};

}  // namespace

// ---- marks, axes, legends -------------------------------------------------------------------

void draw_arrow(Canvas& c, Point a, Point b, const Stroke& s, double head) {
  c.line(a, b, s);
  const double ang = std::atan2(b.y - a.y, b.x - a.x);
  const double spread = 0.4;
  const Point l{b.x - head * std::cos(ang - spread), b.y - head * std::sin(ang - spread)};
  const Point r{b.x - head * std::cos(ang + spread), b.y - head * std::sin(ang + spread)};
  c.polygon({b, l, r}, s.colour, s.alpha, nullptr);
}

void draw_mark(Canvas& c, Point p, const Style& s) {
  const double r = s.size;
  const Stroke st{s.colour, 1.2, s.alpha};
  switch (s.mark) {
    case Mark::dot:
      c.circle(p, r, s.colour, nullptr);
      break;
    case Mark::ring:
      c.circle(p, r, std::nullopt, &st);
      break;
    case Mark::plus:
      c.line({p.x - r, p.y}, {p.x + r, p.y}, st);
      c.line({p.x, p.y - r}, {p.x, p.y + r}, st);
      break;
    case Mark::cross:
      c.line({p.x - r, p.y - r}, {p.x + r, p.y + r}, st);
      c.line({p.x - r, p.y + r}, {p.x + r, p.y - r}, st);
      break;
    case Mark::triangle_up:
      c.polygon({{p.x, p.y - r}, {p.x - r, p.y + r * 0.8}, {p.x + r, p.y + r * 0.8}}, s.colour,
                s.alpha, nullptr);
      break;
    case Mark::square:
      c.polygon({{p.x - r, p.y - r}, {p.x + r, p.y - r}, {p.x + r, p.y + r}, {p.x - r, p.y + r}},
                s.colour, s.alpha, nullptr);
      break;
    case Mark::line:
    case Mark::dashed_line:
      c.line({p.x - 2 * r, p.y}, {p.x + 2 * r, p.y},
             {s.colour, std::max(1.0, r / 2), s.alpha, s.mark == Mark::dashed_line});
      break;
    case Mark::ellipse:
      c.ellipse(p, 2 * r, r, 0.3, {s.colour, 1.0, s.alpha});
      break;
    case Mark::arrow:
      draw_arrow(c, {p.x - 2 * r, p.y}, {p.x + 2 * r, p.y}, {s.colour, 1.2, s.alpha}, 6);
      break;
    case Mark::unit_known:
    case Mark::unit_unknown: {
      const Stroke edge{kBlack, 1.2};
      c.circle(p, r, s.mark == Mark::unit_known ? Rgb{70, 70, 70} : kWhite, &edge);
      break;
    }
  }
}

Axes::Axes(Box box, Range x, Range y, bool equal_scale) : box_(box), x_(x), y_(y) {
  if (!(x_.hi > x_.lo)) x_ = {x_.lo - 1, x_.lo + 1};
  if (!(y_.hi > y_.lo)) y_ = {y_.lo - 1, y_.lo + 1};
  if (!equal_scale) return;
  const double s = std::min(box_.w / (x_.hi - x_.lo), box_.h / (y_.hi - y_.lo));
  const double cx = (x_.lo + x_.hi) / 2, cy = (y_.lo + y_.hi) / 2;
  x_ = {cx - box_.w / s / 2, cx + box_.w / s / 2};
  y_ = {cy - box_.h / s / 2, cy + box_.h / s / 2};
}

Point Axes::map(double x, double y) const {
  return {box_.x + (x - x_.lo) / (x_.hi - x_.lo) * box_.w,
          box_.y + box_.h - (y - y_.lo) / (y_.hi - y_.lo) * box_.h};
}

void Axes::frame(Canvas& c, const std::string& title, const std::string& xlabel,
                 const std::string& ylabel) const {
  constexpr double kTick = 12, kLabel = 13;
  // Ticks about 70 px apart along x, 45 px along y: labels never touch.
  const int nx = std::clamp(static_cast<int>(box_.w / 70), 2, 12);
  const int ny = std::clamp(static_cast<int>(box_.h / 45), 2, 12);
  const double sx = nice_step(x_.hi - x_.lo, nx), sy = nice_step(y_.hi - y_.lo, ny);
  const double bottom = box_.y + box_.h;
  c.begin_group("axes");
  for (double v : nice_ticks(x_.lo, x_.hi, nx)) {
    const double px = map(v, 0).x;
    c.line({px, box_.y}, {px, bottom}, {kGrid});
    c.line({px, bottom}, {px, bottom + 5}, {kBlack});
    c.text({px, bottom + 19}, tick_label(v, sx), kTick, Anchor::middle);
  }
  double widest = 0;
  for (double v : nice_ticks(y_.lo, y_.hi, ny)) {
    const double py = map(0, v).y;
    c.line({box_.x, py}, {box_.x + box_.w, py}, {kGrid});
    c.line({box_.x - 5, py}, {box_.x, py}, {kBlack});
    const std::string label = tick_label(v, sy);
    widest = std::max(widest, Canvas::text_width(label, kTick));
    c.text({box_.x - 8, py + 4}, label, kTick, Anchor::end);
  }
  const Stroke edge{kBlack};
  c.polygon(
      {{box_.x, box_.y}, {box_.x + box_.w, box_.y}, {box_.x + box_.w, bottom}, {box_.x, bottom}},
      std::nullopt, 1, &edge);
  c.text({box_.x + box_.w / 2, bottom + 40}, xlabel, kLabel, Anchor::middle);
  c.text({box_.x - 8 - widest - 10, box_.y + box_.h / 2}, ylabel, kLabel, Anchor::middle, kBlack,
         true);
  c.end_group();
  if (!title.empty()) c.text({box_.x, box_.y - 10}, title, 14, Anchor::start, kBlack, false, true);
}

namespace {
constexpr double kLegendText = 12, kLegendRow = 18, kLegendKey = 30;
}

double legend_width(const std::vector<LegendEntry>& entries) {
  double w = 0;
  for (const auto& e : entries) w = std::max(w, Canvas::text_width(e.label, kLegendText));
  return w + kLegendKey + 16;
}

double draw_legend(Canvas& c, double x, double y, const std::vector<LegendEntry>& entries,
                   double width) {
  if (entries.empty()) return 0;
  if (width <= 0) width = legend_width(entries);
  const double h = 8 + kLegendRow * static_cast<double>(entries.size());
  c.begin_group("legend");
  const Stroke edge{kLightGrey};
  c.polygon({{x, y}, {x + width, y}, {x + width, y + h}, {x, y + h}}, kWhite, 0.9, &edge);
  double row = y + 4 + kLegendRow / 2;
  for (const auto& e : entries) {
    draw_mark(c, {x + 6 + kLegendKey / 2, row}, e.style);
    c.text({x + 10 + kLegendKey, row + 4}, e.label, kLegendText, Anchor::start);
    row += kLegendRow;
  }
  c.end_group();
  return h;
}

// ---- output ---------------------------------------------------------------------------------

std::string render_svg(int width, int height, const Draw& draw) {
  SvgCanvas svg(width, height);
  draw(svg);
  return svg.finish();
}

namespace {

constexpr double kPngScale = 2.0;

hal::Status write_png(const std::filesystem::path& path, int width, int height, const Draw& draw) {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, static_cast<int>(width * kPngScale),
                                 static_cast<int>(height * kPngScale)),
      cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surface.get()), cairo_destroy);
  cairo_scale(cr.get(), kPngScale, kPngScale);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  CairoCanvas canvas(cr.get());
  draw(canvas);
  cairo_surface_flush(surface.get());
  if (const auto st = cairo_surface_write_to_png(surface.get(), path.c_str());
      st != CAIRO_STATUS_SUCCESS)
    return hal::make_error(
        hal::ErrorKind::io,
        fmt::format("cannot write figure '{}': {}", path.string(), cairo_status_to_string(st)));
  return {};
}

hal::Status write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) return hal::errno_error("cannot write figure '" + path.string() + "'", errno);
  out << text;
  if (!out) return hal::errno_error("writing figure '" + path.string() + "'", errno);
  return {};
}

}  // namespace

hal::Status write_figure_file(const std::filesystem::path& path, int width, int height,
                              const Draw& draw) {
  const std::string ext = path.extension().string();
  if (ext == ".svg") return write_text(path, render_svg(width, height, draw));
  if (ext == ".png") return write_png(path, width, height, draw);
  return hal::make_error(hal::ErrorKind::invalid_argument,
                         "figure '" + path.string() + "': the extension must be .svg or .png");
}

hal::Result<std::vector<std::filesystem::path>> write_figure(const std::filesystem::path& stem,
                                                             int width, int height,
                                                             const Draw& draw) {
  std::vector<std::filesystem::path> out;
  for (const char* ext : {".svg", ".png"}) {
    auto p = stem;
    p += ext;
    SWARMLOC_TRY(write_figure_file(p, width, height, draw));
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace swarmloc::plot
