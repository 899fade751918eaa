// Per-pixel conversions must agree with OpenCV's, so a colour model means the same thing in the
// particle detector, the OpenCV baseline and any OpenCV tool used to tune it.
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "swarmloc/vision/image.hpp"
#include "swarmloc/vision/random.hpp"

using namespace swarmloc::vision;

TEST_CASE("bgr_to_hsv is bit-exact with cv::cvtColor(COLOR_BGR2HSV)") {
  Rng rng(7);
  cv::Mat bgr(256, 256, CV_8UC3);
  for (int i = 0; i < bgr.rows; ++i)
    for (int j = 0; j < bgr.cols; ++j) {
      const auto r = rng.next();
      bgr.at<cv::Vec3b>(i, j) =
          cv::Vec3b(static_cast<uchar>(r), static_cast<uchar>(r >> 8), static_cast<uchar>(r >> 16));
    }
  // plus the greys and the pure hues, where the integer tables have their edge cases
  for (int j = 0; j < 256; ++j) {
    bgr.at<cv::Vec3b>(0, j) =
        cv::Vec3b(static_cast<uchar>(j), static_cast<uchar>(j), static_cast<uchar>(j));
    bgr.at<cv::Vec3b>(1, j) = cv::Vec3b(0, 0, static_cast<uchar>(j));
    bgr.at<cv::Vec3b>(2, j) = cv::Vec3b(static_cast<uchar>(j), 0, 255);
  }
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  int mismatches = 0;
  for (int i = 0; i < bgr.rows; ++i)
    for (int j = 0; j < bgr.cols; ++j) {
      const auto c = bgr.at<cv::Vec3b>(i, j);
      const Hsv mine = bgr_to_hsv(Bgr{c[0], c[1], c[2]});
      const auto ref = hsv.at<cv::Vec3b>(i, j);
      if (mine.h != ref[0] || mine.s != ref[1] || mine.v != ref[2]) ++mismatches;
    }
  CHECK(mismatches == 0);
}

TEST_CASE("yuv_to_bgr matches OpenCV's UYVY and YUYV decoding within one level") {
  Rng rng(11);
  cv::Mat uyvy(64, 128, CV_8UC2), yuyv(64, 128, CV_8UC2);
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 128; j += 2) {
      const auto r = rng.next();
      const auto u = static_cast<uchar>(r), y0 = static_cast<uchar>(r >> 8),
                 v = static_cast<uchar>(r >> 16), y1 = static_cast<uchar>(r >> 24);
      uyvy.at<cv::Vec2b>(i, j) = cv::Vec2b(u, y0);
      uyvy.at<cv::Vec2b>(i, j + 1) = cv::Vec2b(v, y1);
      yuyv.at<cv::Vec2b>(i, j) = cv::Vec2b(y0, u);
      yuyv.at<cv::Vec2b>(i, j + 1) = cv::Vec2b(y1, v);
    }
  cv::Mat ref_u, ref_y;
  cv::cvtColor(uyvy, ref_u, cv::COLOR_YUV2BGR_UYVY);
  cv::cvtColor(yuyv, ref_y, cv::COLOR_YUV2BGR_YUYV);
  const ImageView vu{uyvy.data, PixelFormat::uyvy, 128, 64, static_cast<int>(uyvy.step)};
  const ImageView vy{yuyv.data, PixelFormat::yuyv, 128, 64, static_cast<int>(yuyv.step)};
  int worst = 0;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 128; ++j) {
      const Bgr a = pixel_bgr(vu, j, i), b = pixel_bgr(vy, j, i);
      const auto ra = ref_u.at<cv::Vec3b>(i, j), rb = ref_y.at<cv::Vec3b>(i, j);
      worst = std::max({worst, std::abs(a.b - ra[0]), std::abs(a.g - ra[1]), std::abs(a.r - ra[2]),
                        std::abs(b.b - rb[0]), std::abs(b.g - rb[1]), std::abs(b.r - rb[2])});
    }
  CHECK(worst <= 1);
}

TEST_CASE("bgr_to_yuv round-trips through yuv_to_bgr within quantisation") {
  Rng rng(3);
  int worst = 0;
  for (int i = 0; i < 5000; ++i) {
    const auto r = rng.next();
    const Bgr c{static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(r >> 8),
                static_cast<std::uint8_t>(r >> 16)};
    const Yuv y = bgr_to_yuv(c);
    const Bgr back = yuv_to_bgr(y.y, y.u, y.v);
    worst =
        std::max({worst, std::abs(back.b - c.b), std::abs(back.g - c.g), std::abs(back.r - c.r)});
  }
  CHECK(worst <= 3);
}

TEST_CASE("hsv_to_bgr inverts bgr_to_hsv for saturated colours") {
  for (int h = 0; h < 180; h += 5) {
    const Hsv in{static_cast<std::uint8_t>(h), 220, 200};
    const Hsv out = bgr_to_hsv(hsv_to_bgr(in));
    CHECK(std::abs(out.h - in.h) <= 1);
    CHECK(std::abs(out.s - in.s) <= 2);
    CHECK(std::abs(out.v - in.v) <= 1);
  }
}

TEST_CASE("an HSV range with h_min > h_max wraps across hue 179 -> 0") {
  const HsvRange red{170, 8, 100, 255, 50, 255};
  CHECK(red.contains({175, 200, 200}));
  CHECK(red.contains({0, 200, 200}));
  CHECK(red.contains({8, 200, 200}));
  CHECK_FALSE(red.contains({9, 200, 200}));
  CHECK_FALSE(red.contains({169, 200, 200}));
  CHECK_FALSE(red.contains({0, 99, 200}));  // unsaturated: grey, whatever its hue
  const HsvRange bad{0, 200, 0, 255, 0, 255};
  const auto s = bad.validate("landmark.upper");
  REQUIRE_FALSE(s.ok());
  CHECK_THAT(s.error().message, Catch::Contains("landmark.upper.hue"));
}

TEST_CASE("image views refuse compressed formats, odd 4:2:2 widths and short buffers") {
  std::vector<std::uint8_t> buf(100);
  ImageView v{buf.data(), PixelFormat::mjpeg, 10, 5, 20};
  CHECK(v.validate(buf.size()).error().kind == swarmloc::hal::ErrorKind::unsupported);
  v.format = PixelFormat::uyvy;
  v.width = 9;
  CHECK_THAT(v.validate(buf.size()).error().message, Catch::Contains("even"));
  v.width = 10;
  CHECK(v.validate(buf.size()).ok());
  CHECK_THAT(v.validate(99).error().message, Catch::Contains("100 needed"));
}

TEST_CASE("contains_bgr agrees with contains(bgr_to_hsv) on every early exit") {
  const HsvRange r{170, 8, 100, 220, 50, 240};
  Rng rng(5);
  for (int i = 0; i < 20000; ++i) {
    const auto x = rng.next();
    const Bgr c{static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(x >> 8),
                static_cast<std::uint8_t>(x >> 16)};
    REQUIRE(r.contains_bgr(c) == r.contains(bgr_to_hsv(c)));
  }
}
