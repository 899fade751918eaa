// The sampling-based landmark detector of thesis §3.3.2 (after Jang et al. [57], improved with
// HSV, two pixel lines per sample and constant weights, Fig. 3.10).
//
// Each particle is a candidate landmark centre with a velocity on the image and a half
// separation d: its measurement reads one short horizontal line of pixels d above the centre
// (must be the upper colour) and one d below (the lower colour); the lines are
// line_length_ratio * 2d long. A particle whose every sampled pixel is inside the colour model
// gets hit_weight, any other miss_weight, so that after low-variance resampling the particles
// fill the region of valid centres uniformly, and that region is symmetric about the colour
// transition: their mean is the landmark centre (the thesis's argument against colour-distance
// weights, which bias the mean towards the cleaner side).
//
// Only the sampled pixels are converted to HSV (OpenCV's integer conversion), straight from
// the BGR, YUYV or UYVY frame buffer. All memory is allocated in the constructor: detect()
// does not touch the heap.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "swarmloc/parallel/pool.hpp"
#include "swarmloc/vision/detector.hpp"
#include "swarmloc/vision/random.hpp"

namespace swarmloc::vision {

struct ParticleDetectorConfig {
  int particles = 4000;  // thesis: 4000 samples
  LandmarkColours colours{};
  double line_length_ratio = 0.5;       // sample-line length / separation 2d (chosen empirically)
  int samples_per_line = 8;             // pixels read along each line
  double min_half_separation_px = 2.0;  // d range: covers 0.5-8 m at 60.2 deg HFOV, 1080p
  double max_half_separation_px = 260.0;
  double position_sigma_px = 4.0;  // diffusion per frame: "large variances are added"
  // ... plus this fraction of the particle's half separation: with constant weights the cloud
  // only spreads over the landmark by diffusion, so a near (large) landmark needs larger steps
  // for the mean to settle on its centre within a few frames.
  double position_sigma_size_ratio = 0.4;
  double velocity_sigma_px = 3.0;
  double velocity_damping = 0.7;  // keeps velocities bounded while the target is lost
  double half_separation_log_sigma = 0.08;
  double random_fraction = 0.02;  // re-drawn uniformly each frame (reacquisition)
  double hit_weight = 1.0;        // constant weights (thesis Fig. 3.10)
  double miss_weight = 1e-4;
  int border_px = 2;               // particles reflect at this in-frame boundary
  int min_support = 20;            // particles that must match to call it detected
  double detect_spread_px = 25.0;  // detected if spread <= max(this, ratio * size)
  double detect_spread_size_ratio = 1.0;
  std::uint64_t seed = 1;

  [[nodiscard]] hal::Status validate() const;
};

struct Particle {
  float x, y;    // candidate centre, px
  float vx, vy;  // px per frame
  float d;       // half separation between the two sampled lines, px
};

class ParticleDetector final : public Detector {
 public:
  // The configuration must be valid (see create()).
  explicit ParticleDetector(const ParticleDetectorConfig& config);
  static hal::Result<ParticleDetector> create(const ParticleDetectorConfig& config);

  hal::Result<Detection> detect(const ImageView& image, hal::TimePoint timestamp) override;
  void reset() override;
  [[nodiscard]] std::string_view name() const override { return "particle"; }

  // The particles are weighed on the pool's threads (nullptr: on the caller's). The detections
  // are the same either way: each particle's weight is its own pixels' alone.
  void set_pool(parallel::Pool* pool) noexcept { pool_ = pool; }

  [[nodiscard]] std::span<const Particle> particles() const { return particles_; }
  [[nodiscard]] const ParticleDetectorConfig& config() const { return config_; }

 private:
  template <PixelFormat F>
  void weigh(const ImageView& image);
  // Weighs particles [first, end): the chunk one thread of weigh() takes.
  template <PixelFormat F>
  void weigh_range(const ImageView& image, std::size_t first, std::size_t end);
  void predict(int width, int height);
  void resample(int width, int height);
  void draw_uniform(Particle& p, int width, int height);

  ParticleDetectorConfig config_;
  Rng rng_;
  std::vector<Particle> particles_;
  std::vector<Particle> scratch_;
  std::vector<double> weights_;
  std::vector<std::uint8_t> hit_;
  int width_ = 0;  // size the particles were initialised for (0 = not yet)
  int height_ = 0;
  parallel::Pool* pool_ = nullptr;
};

}  // namespace swarmloc::vision
