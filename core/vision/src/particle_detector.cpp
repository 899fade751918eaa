#include "swarmloc/vision/particle_detector.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace swarmloc::vision {

namespace {

hal::Error bad(const std::string& what) {
  return hal::make_error(hal::ErrorKind::invalid_argument, "particle detector: " + what);
}

// Reflects v into [lo, hi] and reports whether it bounced (the thesis: "the samples will
// reverse their moving directions after reaching the boundary").
bool reflect(float& v, float lo, float hi) {
  if (v >= lo && v <= hi) return false;
  const float span = hi - lo;
  if (span <= 0) {
    v = lo;
    return true;
  }
  float t = std::fmod(v - lo, 2 * span);
  if (t < 0) t += 2 * span;
  v = lo + (t <= span ? t : 2 * span - t);
  return true;
}

}  // namespace

hal::Status LandmarkColours::validate() const {
  SWARMLOC_TRY(upper.validate("landmark.upper"));
  SWARMLOC_TRY(lower.validate("landmark.lower"));
  return {};
}

hal::Status ParticleDetectorConfig::validate() const {
  SWARMLOC_TRY(colours.validate());
  if (particles < 10 || particles > 1'000'000)
    return bad("particles must be in [10, 1000000], got " + std::to_string(particles));
  if (!(line_length_ratio >= 0.0 && line_length_ratio <= 4.0))
    return bad("line_length_ratio must be in [0, 4], got " + std::to_string(line_length_ratio));
  if (samples_per_line < 1 || samples_per_line > 64)
    return bad("samples_per_line must be in [1, 64], got " + std::to_string(samples_per_line));
  if (!(min_half_separation_px >= 1.0) || !(max_half_separation_px > min_half_separation_px))
    return bad("half separation range must satisfy 1 <= min < max, got [" +
               std::to_string(min_half_separation_px) + ", " +
               std::to_string(max_half_separation_px) + "]");
  if (!(position_sigma_px >= 0) || !(position_sigma_size_ratio >= 0) || !(velocity_sigma_px >= 0) ||
      !(half_separation_log_sigma >= 0))
    return bad("diffusion sigmas must be >= 0");
  if (!(velocity_damping >= 0 && velocity_damping <= 1))
    return bad("velocity_damping must be in [0, 1], got " + std::to_string(velocity_damping));
  if (!(random_fraction >= 0 && random_fraction < 1))
    return bad("random_fraction must be in [0, 1), got " + std::to_string(random_fraction));
  if (!(hit_weight > 0) || !(miss_weight > 0) || !(miss_weight < hit_weight))
    return bad("weights must satisfy 0 < miss_weight < hit_weight");
  if (border_px < 0) return bad("border_px must be >= 0");
  if (min_support < 1) return bad("min_support must be >= 1");
  if (!(detect_spread_px > 0) || !(detect_spread_size_ratio >= 0))
    return bad("detect_spread_px must be > 0 and detect_spread_size_ratio >= 0");
  return {};
}

ParticleDetector::ParticleDetector(const ParticleDetectorConfig& config)
    : config_(config),
      rng_(config.seed),
      particles_(static_cast<std::size_t>(config.particles)),
      scratch_(static_cast<std::size_t>(config.particles)),
      weights_(static_cast<std::size_t>(config.particles)),
      hit_(static_cast<std::size_t>(config.particles)) {}

hal::Result<ParticleDetector> ParticleDetector::create(const ParticleDetectorConfig& config) {
  SWARMLOC_TRY(config.validate());
  return ParticleDetector(config);
}

void ParticleDetector::reset() {
  rng_.reseed(config_.seed);
  width_ = height_ = 0;
}

void ParticleDetector::draw_uniform(Particle& p, int width, int height) {
  const auto b = static_cast<double>(config_.border_px);
  p.x = static_cast<float>(rng_.uniform(b, width - 1 - b));
  p.y = static_cast<float>(rng_.uniform(b, height - 1 - b));
  p.vx = p.vy = 0.0f;
  // log-uniform: the landmark's apparent size scales with 1/distance
  const double lo = std::log(config_.min_half_separation_px);
  const double hi = std::log(config_.max_half_separation_px);
  p.d = static_cast<float>(std::exp(rng_.uniform(lo, hi)));
}

void ParticleDetector::predict(int width, int height) {
  const auto ps = static_cast<float>(config_.position_sigma_px);
  const auto pr = static_cast<float>(config_.position_sigma_size_ratio);
  const auto vs = static_cast<float>(config_.velocity_sigma_px);
  const auto damp = static_cast<float>(config_.velocity_damping);
  const auto ds = static_cast<float>(config_.half_separation_log_sigma);
  const auto b = static_cast<float>(config_.border_px);
  const auto xmax = static_cast<float>(width - 1) - b;
  const auto ymax = static_cast<float>(height - 1) - b;
  const auto dmin = static_cast<float>(config_.min_half_separation_px);
  const auto dmax = static_cast<float>(config_.max_half_separation_px);
  for (auto& p : particles_) {
    // constant-velocity model with large diffusion on position and velocity (§3.3.2)
    p.vx = damp * p.vx + vs * rng_.normal();
    p.vy = damp * p.vy + vs * rng_.normal();
    const float sigma = ps + pr * p.d;
    p.x += p.vx + sigma * rng_.normal();
    p.y += p.vy + sigma * rng_.normal();
    if (reflect(p.x, b, xmax)) p.vx = -p.vx;
    if (reflect(p.y, b, ymax)) p.vy = -p.vy;
    // the separation is itself a random variable (Jang et al.), walked in log space
    p.d = std::clamp(p.d * (1.0f + ds * rng_.normal()), dmin, dmax);
  }
}

template <PixelFormat F>
void ParticleDetector::weigh(const ImageView& image) {
  parallel::for_each(pool_, particles_.size(), [&](std::size_t first, std::size_t end) {
    weigh_range<F>(image, first, end);
  });
}

template <PixelFormat F>
void ParticleDetector::weigh_range(const ImageView& image, std::size_t first, std::size_t end) {
  ImageView img = image;
  img.format = F;  // lets the compiler fold pixel_bgr's switch
  const HsvRange up = config_.colours.upper;
  const HsvRange lo = config_.colours.lower;
  const int k = config_.samples_per_line;
  const auto ratio = static_cast<float>(config_.line_length_ratio);
  const auto wmax = static_cast<float>(img.width - 1), hmax = static_cast<float>(img.height - 1);
  for (std::size_t i = first; i < end; ++i) {
    const Particle& p = particles_[i];
    const float half_len = ratio * p.d;  // line length = ratio * 2d
    const float fx0 = p.x - half_len, fx1 = p.x + half_len;
    const float fyu = p.y - p.d, fyl = p.y + p.d;
    bool ok = fx0 >= 0.0f && fx1 <= wmax && fyu >= 0.0f && fyl <= hmax;
    if (ok) {
      // positions are continuous, pixels integer (§3.3.2): round; all >= 0 here
      const int cx = static_cast<int>(p.x + 0.5f);
      const int yu = static_cast<int>(fyu + 0.5f), yl = static_cast<int>(fyl + 0.5f);
      // Centre pixels first: a particle off the landmark almost always fails on the first read.
      ok = up.contains_bgr(pixel_bgr(img, cx, yu)) && lo.contains_bgr(pixel_bgr(img, cx, yl));
      if (ok && k > 1) {
        const float step = (fx1 - fx0) / static_cast<float>(k - 1);
        for (int s = 0; s < k && ok; ++s) {
          const int x = static_cast<int>(fx0 + static_cast<float>(s) * step + 0.5f);
          ok = up.contains_bgr(pixel_bgr(img, x, yu)) && lo.contains_bgr(pixel_bgr(img, x, yl));
        }
      }
    }
    hit_[i] = ok ? 1 : 0;
    weights_[i] = ok ? config_.hit_weight : config_.miss_weight;
  }
}

void ParticleDetector::resample(int width, int height) {
  // Low-variance (systematic) resampling, Thrun et al., Probabilistic Robotics, Table 4.4.
  const std::size_t n = particles_.size();
  double total = 0;
  for (double w : weights_) total += w;
  const double step = total / static_cast<double>(n);
  double u = rng_.uniform() * step;
  double c = weights_[0];
  std::size_t i = 0;
  for (std::size_t m = 0; m < n; ++m) {
    while (u > c && i + 1 < n) c += weights_[++i];
    scratch_[m] = particles_[i];
    u += step;
  }
  particles_.swap(scratch_);
  // A few fresh uniform particles each frame keep the whole image under watch, so a landmark
  // appearing elsewhere (or after occlusion) is found even while another region holds the mass.
  if (config_.random_fraction > 0) {
    const auto every = static_cast<std::size_t>(std::max(1.0, 1.0 / config_.random_fraction));
    for (std::size_t m = rng_.next() % every; m < n; m += every)
      draw_uniform(particles_[m], width, height);
  }
}

hal::Result<Detection> ParticleDetector::detect(const ImageView& image, hal::TimePoint timestamp) {
  if (image.data == nullptr || image.width <= 2 * config_.border_px + 2 ||
      image.height <= 2 * config_.border_px + 2)
    return bad("image " + std::to_string(image.width) + "x" + std::to_string(image.height) +
               " is smaller than the in-frame border");
  if (image.width != width_ || image.height != height_) {
    // Initially the samples are uniformly distributed over the image (§3.3.2).
    for (auto& p : particles_) draw_uniform(p, image.width, image.height);
    width_ = image.width;
    height_ = image.height;
  } else {
    predict(image.width, image.height);
  }
  switch (image.format) {
    case PixelFormat::bgr24:
      weigh<PixelFormat::bgr24>(image);
      break;
    case PixelFormat::yuyv:
      weigh<PixelFormat::yuyv>(image);
      break;
    case PixelFormat::uyvy:
      weigh<PixelFormat::uyvy>(image);
      break;
    default:
      return hal::make_error(hal::ErrorKind::unsupported,
                             std::string("particle detector: cannot sample ") +
                                 std::string(hal::to_string(image.format)) +
                                 " frames (BGR24, YUYV or UYVY only)");
  }

  // Weighted mean and spread of the samples (§3.3.2), before resampling adds fresh ones.
  double sw = 0, sx = 0, sy = 0, sd = 0;
  int support = 0;
  const std::size_t n = particles_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights_[i];
    sw += w;
    sx += w * particles_[i].x;
    sy += w * particles_[i].y;
    if (hit_[i]) {
      ++support;
      sd += particles_[i].d;
    }
  }
  Detection det;
  det.timestamp = timestamp;
  det.support = support;
  det.x = sx / sw;
  det.y = sy / sw;
  double vx = 0, vy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = particles_[i].x - det.x, dy = particles_[i].y - det.y;
    vx += weights_[i] * dx * dx;
    vy += weights_[i] * dy * dy;
  }
  det.spread_px = std::sqrt((vx + vy) / sw);
  det.size_px = support > 0 ? 2.0 * sd / support : 0.0;
  const double limit =
      std::max(config_.detect_spread_px, config_.detect_spread_size_ratio * det.size_px);
  det.detected = support >= config_.min_support && det.spread_px <= limit;

  resample(image.width, image.height);
  return det;
}

}  // namespace swarmloc::vision
