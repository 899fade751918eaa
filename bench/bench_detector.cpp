// Thesis §3.3.2 detector on a 1920x1080 UYVY frame, 4000 particles, one core, against the
// OpenCV full-frame baseline (cvtColor -> inRange -> connected components) on the same frame.
// Target: particle detector <= 1.5 ms median per frame, >= 4x faster than baseline.
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

#include "swarmloc/vision/opencv_baseline.hpp"
#include "swarmloc/vision/particle_detector.hpp"
#include "swarmloc/vision/render.hpp"

using namespace swarmloc::vision;

namespace {

const RenderedFrame& frame(bool with_landmark) {
  static const RenderedFrame frames[2] = {
      [] {
        Scene s;
        s.noise_sigma = 6;
        return std::move(render_frame(s, PixelFormat::uyvy).value());
      }(),
      [] {
        Scene s;
        s.noise_sigma = 6;
        RenderedLandmark l;
        const PixelSize size = landmark_size_px(3.0);
        l.cx = 1100;
        l.cy = 500;
        l.width_px = size.width_px;
        l.height_px = size.height_px;
        s.landmark = l;
        return std::move(render_frame(s, PixelFormat::uyvy).value());
      }()};
  return frames[with_landmark ? 1 : 0];
}

// state.range(0): 1 = landmark in view and tracked, 0 = searching an empty frame
void BM_ParticleDetector(benchmark::State& state) {
  const ImageView img = frame(state.range(0) != 0).view();
  ParticleDetector det(ParticleDetectorConfig{});
  for (int i = 0; i < 30; ++i) (void)det.detect(img, {});  // converge first
  Detection d;
  for (auto _ : state) {
    d = det.detect(img, {}).value();
    benchmark::DoNotOptimize(d);
  }
  state.counters["detected"] = d.detected ? 1 : 0;
  state.counters["support"] = d.support;
}
BENCHMARK(BM_ParticleDetector)
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

void BM_OpenCvBaseline(benchmark::State& state) {
  cv::setNumThreads(1);  // one core, like the particle detector
  const ImageView img = frame(true).view();
  OpenCvBaselineDetector det;
  Detection d;
  for (auto _ : state) {
    d = det.detect(img, {}).value();
    benchmark::DoNotOptimize(d);
  }
  state.counters["detected"] = d.detected ? 1 : 0;
}
BENCHMARK(BM_OpenCvBaseline)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
