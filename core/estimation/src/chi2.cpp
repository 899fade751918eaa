#include "swarmloc/estimation/chi2.hpp"

#include <algorithm>
#include <cmath>

namespace swarmloc::estimation {

namespace {

// Series for P(a, x), good below x = a + 1.
double series_p(double a, double x, double log_prefix) {
  double term = 1.0 / a;
  double sum = term;
  for (int n = 1; n < 100000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * 1e-15) break;
  }
  return std::min(1.0, sum * std::exp(log_prefix));
}

// Lentz continued fraction for Q(a, x), good above x = a + 1.
double fraction_q(double a, double x, double log_prefix) {
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-15) break;
  }
  return std::clamp(std::exp(log_prefix) * h, 0.0, 1.0);
}

double log_prefix(double a, double x) {
  return -x + a * std::log(x) - std::lgamma(a);
}

}  // namespace

double gamma_p(double a, double x) {
  if (x <= 0.0) return 0.0;
  if (x < a + 1.0) return series_p(a, x, log_prefix(a, x));
  return 1.0 - fraction_q(a, x, log_prefix(a, x));
}

double gamma_q(double a, double x) {
  if (x <= 0.0) return 1.0;
  if (x < a + 1.0) return 1.0 - series_p(a, x, log_prefix(a, x));
  return fraction_q(a, x, log_prefix(a, x));
}

}  // namespace swarmloc::estimation
