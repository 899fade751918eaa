// A small, fast, seedable generator (xoshiro256+, Blackman & Vigna) for the detector and the
// renderer: deterministic across platforms (std distributions are not), no heap.
#pragma once

#include <cstdint>

namespace swarmloc::vision {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1) { reseed(seed); }

  void reseed(std::uint64_t seed) {
    for (auto& s : s_) {  // splitmix64 expands the seed into the state
      seed += 0x9e3779b97f4a7c15ULL;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      s = z ^ (z >> 31);
    }
  }

  std::uint64_t next() noexcept {
    const std::uint64_t result = s_[0] + s_[3];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = (s_[3] << 45) | (s_[3] >> 19);
    return result;
  }

  // Uniform in [0, 1).
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

  // Approximately standard normal: Irwin-Hall sum of four 16-bit uniforms, rescaled to unit
  // variance. Tails stop at +-3.46 sigma, which is all diffusion noise needs, and it costs one
  // generator call instead of a log, a sqrt and a sine.
  float normal() noexcept {
    const std::uint64_t r = next();
    const auto sum =
        static_cast<float>((r & 0xffff) + ((r >> 16) & 0xffff) + ((r >> 32) & 0xffff) + (r >> 48));
    // mean 4 * 32767.5, variance 4 * (65536^2 - 1) / 12
    return (sum - 131070.0f) * (1.0f / 37837.2f);
  }

 private:
  std::uint64_t s_[4]{};
};

}  // namespace swarmloc::vision
