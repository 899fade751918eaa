// "No per-frame heap allocation in the detector loop", checked by counting every
// operator new in this test binary while detect() runs.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>

#include "swarmloc/vision/particle_detector.hpp"
#include "swarmloc/vision/render.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

namespace {
void* counted_malloc(std::size_t n) noexcept {
  ++g_allocations;
  return std::malloc(n == 0 ? 1 : n);
}
}  // namespace

// Every unaligned form is replaced, so that whatever allocates through one of them frees
// through ours (a sanitizer's operator new paired with our free is an alloc-dealloc
// mismatch). The aligned forms keep the library's pair.
void* operator new(std::size_t n) {
  if (void* p = counted_malloc(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (void* p = counted_malloc(n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return counted_malloc(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return counted_malloc(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}

using namespace swarmloc::vision;

TEST_CASE("the particle detector does not allocate per frame") {
  Scene s;
  s.noise_sigma = 4;
  RenderedLandmark l;
  const PixelSize size = landmark_size_px(3.0);
  l.width_px = size.width_px;
  l.height_px = size.height_px;
  s.landmark = l;
  auto frame = render_frame(s, PixelFormat::uyvy);
  REQUIRE(frame.ok());
  const ImageView img = frame->view();
  ParticleDetector det(ParticleDetectorConfig{});
  REQUIRE(det.detect(img, {}).ok());  // first frame initialises the particles
  const long before = g_allocations.load();
  REQUIRE(before > 0);  // the hook sees allocations (the frame buffer, the particles)
  bool detected = false;
  for (int i = 0; i < 20; ++i) detected = det.detect(img, {}).value().detected;
  const long during = g_allocations.load() - before;
  CHECK(detected);
  CHECK(during == 0);
}
