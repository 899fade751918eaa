// The characterization figure: (a) readings vs truth as box plots with the fitted line
// (thesis Fig. 3.15), (b) σ vs true distance (Fig. 3.16). Drawn once through a tiny canvas
// interface, rendered as SVG text or as a PNG through OpenCV.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "swarmloc/sensing/lidar_characterization.hpp"

namespace swarmloc::sensing {

namespace {

struct Rgb {
  int r, g, b;
};
constexpr Rgb kBlack{0, 0, 0}, kGrey{150, 150, 150}, kBlue{31, 119, 180}, kRed{214, 39, 40},
    kLight{225, 225, 225};

class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void line(double x1, double y1, double x2, double y2, Rgb c, double w) = 0;
  virtual void rect(double x, double y, double w, double h, Rgb stroke, bool fill, Rgb fill_c) = 0;
  virtual void dot(double x, double y, double r, Rgb c) = 0;
  // anchor: 0 start, 1 middle, 2 end; rotated = vertical text (y-axis labels)
  virtual void text(double x, double y, const std::string& s, double size, int anchor,
                    bool rotated = false) = 0;
};

std::string fmt_num(double v) {
  char buf[32];
  if (std::fabs(v) >= 100 || v == std::floor(v))
    std::snprintf(buf, sizeof buf, "%.0f", v);
  else
    std::snprintf(buf, sizeof buf, "%.2g", v);
  return buf;
}

class SvgCanvas final : public Canvas {
 public:
  SvgCanvas(int w, int h) {
    out_ << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
         << "\" viewBox=\"0 0 " << w << " " << h << "\" font-family=\"sans-serif\">\n"
         << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  }
  static std::string col(Rgb c) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
    return buf;
  }
  void line(double x1, double y1, double x2, double y2, Rgb c, double w) override {
    out_ << "<line x1=\"" << x1 << "\" y1=\"" << y1 << "\" x2=\"" << x2 << "\" y2=\"" << y2
         << "\" stroke=\"" << col(c) << "\" stroke-width=\"" << w << "\"/>\n";
  }
  void rect(double x, double y, double w, double h, Rgb stroke, bool fill, Rgb fill_c) override {
    out_ << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << w << "\" height=\"" << h
         << "\" stroke=\"" << col(stroke) << "\" fill=\""
         << (fill ? col(fill_c) : std::string("none")) << "\"/>\n";
  }
  void dot(double x, double y, double r, Rgb c) override {
    out_ << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"" << r << "\" fill=\"" << col(c)
         << "\"/>\n";
  }
  void text(double x, double y, const std::string& s, double size, int anchor,
            bool rotated) override {
    static const char* anchors[] = {"start", "middle", "end"};
    out_ << "<text x=\"" << x << "\" y=\"" << y << "\" font-size=\"" << size << "\" text-anchor=\""
         << anchors[anchor] << "\"";
    if (rotated) out_ << " transform=\"rotate(-90 " << x << " " << y << ")\"";
    out_ << ">";
    for (char ch : s) {
      if (ch == '<')
        out_ << "&lt;";
      else if (ch == '>')
        out_ << "&gt;";
      else if (ch == '&')
        out_ << "&amp;";
      else
        out_ << ch;
    }
    out_ << "</text>\n";
  }
  std::string finish() {
    out_ << "</svg>\n";
    return out_.str();
  }

 private:
  std::ostringstream out_;
};

class PngCanvas final : public Canvas {
 public:
  PngCanvas(int w, int h) : img_(h, w, CV_8UC3, cv::Scalar(255, 255, 255)) {}
  static cv::Scalar col(Rgb c) {
    return {static_cast<double>(c.b), static_cast<double>(c.g), static_cast<double>(c.r)};
  }
  static cv::Point pt(double x, double y) {
    return {static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y))};
  }
  void line(double x1, double y1, double x2, double y2, Rgb c, double w) override {
    cv::line(img_, pt(x1, y1), pt(x2, y2), col(c), std::max(1, static_cast<int>(std::lround(w))),
             cv::LINE_AA);
  }
  void rect(double x, double y, double w, double h, Rgb stroke, bool fill, Rgb fill_c) override {
    if (fill) cv::rectangle(img_, pt(x, y), pt(x + w, y + h), col(fill_c), cv::FILLED);
    cv::rectangle(img_, pt(x, y), pt(x + w, y + h), col(stroke), 1);
  }
  void dot(double x, double y, double r, Rgb c) override {
    cv::circle(img_, pt(x, y), std::max(1, static_cast<int>(std::lround(r))), col(c), cv::FILLED,
               cv::LINE_AA);
  }
  void text(double x, double y, const std::string& s, double size, int anchor,
            bool rotated) override {
    const double scale = size / 30.0;
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    if (!rotated) {
      const double dx = anchor == 0 ? 0 : anchor == 1 ? sz.width / 2.0 : sz.width;
      cv::putText(img_, s, pt(x - dx, y), cv::FONT_HERSHEY_SIMPLEX, scale, col(kBlack), 1,
                  cv::LINE_AA);
      return;
    }
    // Render horizontally into a patch, rotate it, paste it.
    cv::Mat patch(sz.height + base + 2, sz.width + 2, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(patch, s, {1, sz.height}, cv::FONT_HERSHEY_SIMPLEX, scale, col(kBlack), 1,
                cv::LINE_AA);
    cv::Mat rot;
    cv::rotate(patch, rot, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int x0 = static_cast<int>(x) - rot.cols;
    const int y0 = static_cast<int>(y) - rot.rows / 2;
    cv::Rect roi(x0, y0, rot.cols, rot.rows);
    roi &= cv::Rect(0, 0, img_.cols, img_.rows);
    if (roi.area() > 0)
      rot(cv::Rect(roi.x - x0, roi.y - y0, roi.width, roi.height)).copyTo(img_(roi));
  }
  const cv::Mat& image() const { return img_; }

 private:
  cv::Mat img_;
};

struct Axis {
  double lo, hi;
  double px0, px1;  // pixel range
  [[nodiscard]] double map(double v) const { return px0 + (v - lo) / (hi - lo) * (px1 - px0); }
};

double nice_step(double span, int target) {
  const double raw = span / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

void frame(Canvas& c, const Axis& x, const Axis& y, const std::string& title, const std::string& xl,
           const std::string& yl) {
  const double sx = nice_step(x.hi - x.lo, 6), sy = nice_step(y.hi - y.lo, 6);
  for (double v = std::ceil(x.lo / sx) * sx; v <= x.hi + 1e-9; v += sx) {
    c.line(x.map(v), y.px0, x.map(v), y.px1, kLight, 1);
    c.line(x.map(v), y.px0, x.map(v), y.px0 + 5, kBlack, 1);
    c.text(x.map(v), y.px0 + 20, fmt_num(v), 12, 1);
  }
  for (double v = std::ceil(y.lo / sy) * sy; v <= y.hi + 1e-9; v += sy) {
    c.line(x.px0, y.map(v), x.px1, y.map(v), kLight, 1);
    c.line(x.px0 - 5, y.map(v), x.px0, y.map(v), kBlack, 1);
    c.text(x.px0 - 8, y.map(v) + 4, fmt_num(v), 12, 2);
  }
  c.rect(x.px0, y.px1, x.px1 - x.px0, y.px0 - y.px1, kBlack, false, kBlack);
  c.text((x.px0 + x.px1) / 2, y.px1 - 12, title, 15, 1);
  c.text((x.px0 + x.px1) / 2, y.px0 + 42, xl, 13, 1);
  c.text(x.px0 - 48, (y.px0 + y.px1) / 2, yl, 13, 1, true);
}

void draw(Canvas& c, const Characterization& ch, int w, int h) {
  const double pw = w / 2.0;
  const double top = 50, bottom = h - 60.0;
  double dmax = 0, rmax = 0, smax = 0;
  for (const auto& d : ch.distances) {
    dmax = std::max(dmax, d.true_mm);
    if (d.n) rmax = std::max(rmax, d.max_cm);
    smax = std::max(smax, d.sd_cm);
  }
  dmax *= 1.05;
  rmax = std::max(rmax, ch.model.reading_cm(dmax)) * 1.05;
  smax = std::max(smax, 0.5) * 1.15;

  // (a) readings vs truth, box plots + fitted line
  const Axis xa{0, dmax, 80, pw - 20}, ya{0, rmax, bottom, top};
  char title[160];
  std::snprintf(title, sizeof title, "%s%s: f(x) = %.4fx %c %.4f", "LiDAR ",
                ch.model.unit.empty() ? "characterization" : ch.model.unit.c_str(), ch.model.k,
                ch.model.b < 0 ? '-' : '+', std::fabs(ch.model.b));
  frame(c, xa, ya, title, "true distance d [mm]", "reading d_M [cm]");
  const double half =
      std::max(2.0, (xa.px1 - xa.px0) / std::max<std::size_t>(ch.distances.size(), 1) * 0.3);
  for (const auto& d : ch.distances) {
    if (d.n == 0) continue;
    const double x = xa.map(d.true_mm);
    c.line(x, ya.map(d.min_cm), x, ya.map(d.max_cm), kGrey, 1);
    c.rect(x - half, ya.map(d.q3_cm), 2 * half, std::max(1.0, ya.map(d.q1_cm) - ya.map(d.q3_cm)),
           kBlue, true, Rgb{198, 219, 239});
    c.line(x - half, ya.map(d.median_cm), x + half, ya.map(d.median_cm), kBlue, 2);
  }
  c.line(xa.map(0), ya.map(std::clamp(ch.model.reading_cm(0), 0.0, rmax)), xa.map(dmax),
         ya.map(ch.model.reading_cm(dmax)), kRed, 1.5);

  // (b) σ vs distance
  const Axis xb{0, dmax, pw + 80, w - 20.0}, yb{0, smax, bottom, top};
  frame(c, xb, yb, "standard deviation of readings", "true distance d [mm]", "sigma [cm]");
  const DistanceStats* prev = nullptr;
  for (const auto& d : ch.distances) {
    if (d.n < 2) continue;
    if (prev)
      c.line(xb.map(prev->true_mm), yb.map(prev->sd_cm), xb.map(d.true_mm), yb.map(d.sd_cm), kBlue,
             1.5);
    c.dot(xb.map(d.true_mm), yb.map(d.sd_cm), 3, kBlue);
    prev = &d;
  }
}

}  // namespace

std::string characterization_svg(const Characterization& c) {
  SvgCanvas svg(1200, 500);
  draw(svg, c, 1200, 500);
  return svg.finish();
}

hal::Status write_characterization_plot(const Characterization& c,
                                        const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".svg") {
    std::ofstream out(path);
    if (!out) return hal::errno_error("cannot write plot '" + path.string() + "'", errno);
    out << characterization_svg(c);
    if (!out) return hal::errno_error("writing plot '" + path.string() + "'", errno);
    return {};
  }
  if (ext == ".png") {
    PngCanvas png(1200, 500);
    draw(png, c, 1200, 500);
    bool ok = false;
    try {
      ok = cv::imwrite(path.string(), png.image());
    } catch (const cv::Exception& e) {
      return hal::make_error(hal::ErrorKind::io,
                             "cannot write plot '" + path.string() + "': " + e.what());
    }
    if (!ok)
      return hal::make_error(hal::ErrorKind::io, "cannot write plot '" + path.string() + "'");
    return {};
  }
  return hal::make_error(hal::ErrorKind::invalid_argument,
                         "plot '" + path.string() + "': the extension must be .svg or .png");
}

}  // namespace swarmloc::sensing
