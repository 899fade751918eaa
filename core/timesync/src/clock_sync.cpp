#include "swarmloc/timesync/clock_sync.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace swarmloc::timesync {

namespace {

// A small negative round trip is the two clocks' rate difference over the server's hold time.
constexpr double kNegativeDelaySlackS = 1e-4;

}  // namespace

void ClockSync::reset() {
  samples_.clear();
  delays_.clear();
  disagreeing_.clear();
  fit_.reset();
  newest_delay_ = 0;
}

std::optional<double> ClockSync::newest_accepted() const {
  if (samples_.empty()) return std::nullopt;
  return samples_.back().midpoint();
}

SampleVerdict ClockSync::add(const SyncSample& s) {
  const double delay = s.delay();
  if (!std::isfinite(s.t1) || !std::isfinite(s.t2) || !std::isfinite(s.t3) ||
      !std::isfinite(s.t4) || s.t4 < s.t1 || s.t3 < s.t2 || delay < -kNegativeDelaySlackS) {
    ++rejected;
    return SampleVerdict::rejected_invalid;
  }
  delays_.push_back(std::max(0.0, delay));
  while (delays_.size() > config_.rtt_history) delays_.pop_front();
  if (delays_.size() >= 4) {
    std::vector<double> sorted(delays_.begin(), delays_.end());
    const auto k = static_cast<std::size_t>(
        std::floor(config_.rtt_percentile * static_cast<double>(sorted.size() - 1)));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    if (delay > sorted[k]) {
      ++rejected;
      return SampleVerdict::rejected_delay;
    }
  }
  if (synced()) {
    const double m = s.midpoint();
    const double bound = std::max(0.0, delay) / 2.0 + 4.0 * sigma_at(m) + config_.step_slack_s;
    if (std::abs(s.offset() - predict(m)) > bound) {
      disagreeing_.push_back(s);
      if (static_cast<int>(disagreeing_.size()) < config_.step_confirm) {
        ++rejected;
        return SampleVerdict::rejected_outlier;
      }
      // The reference moved: what the disagreeing samples say is the clock now.
      samples_.assign(disagreeing_.begin(), disagreeing_.end());
      delays_.clear();
      for (const auto& d : samples_) delays_.push_back(std::max(0.0, d.delay()));
      disagreeing_.clear();
      ++steps;
      newest_delay_ = std::max(0.0, delay);
      refit();
      return SampleVerdict::step;
    }
  }
  disagreeing_.clear();
  samples_.push_back(s);
  while (samples_.size() > config_.window) samples_.pop_front();
  while (!samples_.empty() && samples_.front().midpoint() < s.midpoint() - config_.window_s)
    samples_.pop_front();
  newest_delay_ = std::max(0.0, delay);
  ++accepted;
  refit();
  return SampleVerdict::accepted;
}

void ClockSync::refit() {
  if (samples_.empty()) {
    fit_.reset();
    return;
  }
  double min_delay = samples_.front().delay();
  for (const auto& s : samples_) min_delay = std::min(min_delay, s.delay());
  const double t_ref = samples_.back().midpoint();
  // Weighted least squares of θ = a + b·(t − t_ref), each sample weighted by the variance of
  // its offset error: uniform within ±excess/2 at worst, variance excess²/12, on top of a floor
  // for the legs' difference inside the smallest round trip. The drift has a prior, N(0,
  // drift_prior²): over a short window (the first seconds) the data cannot tell 100 ppm from
  // 0, and a crystal's rate error is bounded, so b starts at 0 and the samples move it as the
  // window grows, instead of a free slope through a few noisy points.
  double sw = 0, swx = 0, swxx = 0, swy = 0, swxy = 0;
  for (const auto& s : samples_) {
    const double excess = std::max(0.0, s.delay() - min_delay);
    const double w =
        1.0 / (config_.sample_floor_s * config_.sample_floor_s + excess * excess / 12.0);
    const double x = s.midpoint() - t_ref, y = s.offset();
    sw += w;
    swx += w * x;
    swxx += w * x * x;
    swy += w * y;
    swxy += w * x * y;
  }
  const double prior = config_.drift_prior_ppm * 1e-6;
  const double nbb = swxx + 1.0 / (prior * prior);
  const double det = sw * nbb - swx * swx;
  Fit f;
  f.t_ref = t_ref;
  f.a = (nbb * swy - swx * swxy) / det;
  f.b = (sw * swxy - swx * swy) / det;
  f.var_a = nbb / det;
  f.var_b = sw / det;
  f.cov_ab = -swx / det;
  fit_ = f;
}

std::optional<double> ClockSync::to_reference(double client_s) const {
  if (!fit_) return std::nullopt;
  return client_s + predict(client_s);
}

std::optional<double> ClockSync::to_client(double reference_s) const {
  if (!fit_) return std::nullopt;
  // reference = c + a + b (c − t_ref)  =>  c = (reference − a + b t_ref) / (1 + b)
  return (reference_s - fit_->a + fit_->b * fit_->t_ref) / (1.0 + fit_->b);
}

double ClockSync::offset_at(double client_s) const {
  return fit_ ? predict(client_s) : 0.0;
}

double ClockSync::sigma_at(double client_s) const {
  if (!fit_) return 0.0;
  const double x = client_s - fit_->t_ref;
  const double var = fit_->var_a + 2.0 * x * fit_->cov_ab + x * x * fit_->var_b;
  return std::sqrt(std::max(0.0, var));
}

}  // namespace swarmloc::timesync
