#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "swarmloc/plot/figure.hpp"

using namespace swarmloc::plot;

namespace {

// Every step between ticks is one value, and it is 1, 2 or 5 times a power of ten.
void check_one_two_five(const std::vector<double>& t) {
  REQUIRE(t.size() >= 2);
  const double step = t[1] - t[0];
  const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  CHECK((std::abs(mantissa - 1) < 1e-6 || std::abs(mantissa - 2) < 1e-6 ||
         std::abs(mantissa - 5) < 1e-6));
  for (std::size_t i = 1; i < t.size(); ++i) CHECK(t[i] - t[i - 1] == Approx(step));
  for (double v : t) CHECK(std::abs(v / step - std::round(v / step)) < 1e-6);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::uint32_t be32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(s[at + i]);
  return v;
}

}  // namespace

TEST_CASE("plot: ticks over a room of 0-9780 mm are round thousands, not floor tiles") {
  const auto t = nice_ticks(0, 9780);
  check_one_two_five(t);
  CHECK(t == std::vector<double>{0, 2000, 4000, 6000, 8000});
  CHECK(nice_range(0, 9780) == std::pair<double, double>{0, 10000});
  CHECK(tick_label(6000, 2000) == "6000");
}

TEST_CASE("plot: ticks over 0-0.02 have the decimals their step needs") {
  const auto t = nice_ticks(0, 0.02);
  check_one_two_five(t);
  REQUIRE(t.size() == 5);
  CHECK(t.back() == Approx(0.02));
  CHECK(tick_label(t[1], t[1] - t[0]) == "0.005");
  CHECK(tick_label(t[2], t[1] - t[0]) == "0.010");
}

TEST_CASE("plot: negative ranges get round ticks and no minus zero") {
  const auto t = nice_ticks(-3.2, -0.4);
  check_one_two_five(t);
  CHECK(t.front() == Approx(-3.0));
  CHECK(t.back() == Approx(-0.5));
  const auto around = nice_ticks(-1.05, 1.05);
  check_one_two_five(around);
  CHECK(std::find(around.begin(), around.end(), 0.0) != around.end());
  CHECK(tick_label(-1e-17, 0.5) == "0.0");
  CHECK(tick_label(-0.5, 0.5) == "-0.5");
  check_one_two_five(nice_ticks(-250, 3300));
}

TEST_CASE("plot: a y axis of 0-200 mm has several ticks, not a single 0") {
  CHECK(nice_ticks(0, 200, 6).size() >= 5);
  CHECK(nice_ticks(0, 200, 6)[1] == Approx(50).epsilon(1.0));  // 20, 50: round, several
}

TEST_CASE("plot: magnification factors are 1-2-5 numbers, at least 1") {
  CHECK(round_factor_at_most(0.3) == 1);
  CHECK(round_factor_at_most(3.9) == 2);
  CHECK(round_factor_at_most(49) == 20);
  CHECK(round_factor_at_most(50) == 50);
  CHECK(round_factor_at_most(120) == 100);
}

TEST_CASE("plot: every legend entry is text inside the SVG's legend group") {
  const std::vector<LegendEntry> entries{{"S1 (error ×20)", {Mark::dot, {44, 160, 44}}},
                                         {"collaborative", {Mark::dot, {214, 39, 40}}},
                                         {"0.25 % of distance", {Mark::dashed_line, kGrey}}};
  const std::string svg = render_svg(400, 300, [&](Canvas& c) {
    Axes ax({60, 30, 300, 200}, {0, 9780}, {0, 0.02});
    ax.frame(c, "title", "distance (mm)", "RMSE (mm)");
    draw_legend(c, 70, 40, entries);
  });
  const auto legend = svg.find("<g class=\"legend\">");
  REQUIRE(legend != std::string::npos);
  const auto end = svg.find("</g>", legend);
  for (const auto& e : entries) {
    const auto at = svg.find(">" + e.label + "<", legend);
    CHECK(at != std::string::npos);
    CHECK(at < end);
  }
  CHECK(svg.find(">8000<") != std::string::npos);
  CHECK(svg.find(">0.015<") != std::string::npos);
  CHECK(svg.find(">609.6<") == std::string::npos);
}

TEST_CASE("plot: the y label sits left of the widest tick label") {
  const std::string svg = render_svg(400, 300, [](Canvas& c) {
    Axes({90, 30, 280, 200}, {0, 1}, {0, 12000}).frame(c, "", "x", "Y LABEL");
  });
  const auto at = svg.find(">Y LABEL<");
  REQUIRE(at != std::string::npos);
  const auto x_at = svg.rfind("x=\"", at);
  const double label_x = std::stod(svg.substr(x_at + 3));
  // "12000" at 12 px is about 36 px wide and right-aligned 8 px left of the frame at 90.
  CHECK(label_x + 8 < 90 - 8 - Canvas::text_width("12000", 12));
}

TEST_CASE("plot: write_figure writes an SVG and a valid PNG of twice the size") {
  const auto stem = std::filesystem::temp_directory_path() / "swarmloc-test-figure";
  auto files = write_figure(stem, 320, 240, [](Canvas& c) {
    Axes ax({50, 20, 250, 180}, {-5, 5}, {-5, 5}, true);
    ax.frame(c, "t", "x (mm)", "y (mm)");
    c.ellipse(ax.map(0, 0), 40, 20, 0.5, {kBlack});
  });
  REQUIRE(files.ok());
  REQUIRE(files->size() == 2);
  const std::string png = slurp(files->at(1));
  REQUIRE(png.size() > 24);
  CHECK(png.substr(0, 8) == "\x89PNG\r\n\x1a\n");
  CHECK(png.substr(12, 4) == "IHDR");
  CHECK(be32(png, 16) == 640);
  CHECK(be32(png, 20) == 480);
  CHECK(slurp(files->at(0)).rfind("<svg", 0) == 0);
  for (const auto& f : *files) std::filesystem::remove(f);
  auto bad = write_figure_file("/nonexistent-dir/x.png", 10, 10, [](Canvas&) {});
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("/nonexistent-dir/x.png"));
  CHECK_FALSE(write_figure_file("x.pdf", 10, 10, [](Canvas&) {}).ok());
}
