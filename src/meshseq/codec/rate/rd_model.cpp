#include "meshseq/codec/rate/rd_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace meshseq::codec {
namespace {

constexpr std::array<double, 13> kShapes = {0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.4, 1.7, 2.0, 2.5};
constexpr double kMinLog2Step = -4.0, kMaxLog2Step = 8.0, kLog2StepDelta = 0.125;
constexpr int kSteps = static_cast<int>((kMaxLog2Step - kMinLog2Step) / kLog2StepDelta) + 1;

// Regularized lower incomplete gamma function P(a, x): the power series for
// x < a + 1, else the continued fraction for Q = 1 - P (modified Lentz).
double gamma_p(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_prefactor = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1.0) {
    double ap = a, term = 1.0 / a, sum = term;
    for (int n = 0; n < 1000; ++n) {
      ap += 1.0;
      term *= x / ap;
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-16) break;
    }
    return std::min(1.0, sum * std::exp(log_prefactor));
  }
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return std::max(0.0, 1.0 - std::exp(log_prefactor) * h);
}

// Unit-variance GGD of shape nu, one side (x >= 0): partial moments
// M_m(u) = integral_0^u x^m p(x) dx.
struct Ggd {
  explicit Ggd(double nu) : nu(nu) {
    alpha = std::sqrt(std::tgamma(1.0 / nu) / std::tgamma(3.0 / nu));
    for (int m = 0; m < 3; ++m) {
      scale[m] = std::pow(alpha, m) * std::tgamma((m + 1) / nu) / (2.0 * std::tgamma(1.0 / nu));
    }
  }
  double partial(int m, double u) const { return scale[m] * gamma_p((m + 1) / nu, std::pow(u / alpha, nu)); }
  // Differential entropy in bits.
  double entropy_bits() const {
    return (1.0 / nu) / std::log(2.0) + std::log2(2.0 * alpha * std::tgamma(1.0 / nu) / nu);
  }
  double nu, alpha, scale[3];
};

RateDistortion exact_rate_distortion(const Ggd& g, double step) {
  // Bin 0: [-step/2, step/2], reconstruction 0.
  double m0 = g.partial(0, step / 2), m2 = g.partial(2, step / 2);
  double p0 = 2.0 * m0;
  double rate = p0 > 0 ? -p0 * std::log2(p0) : 0.0;
  double dist = 2.0 * m2;
  double prev0 = m0, prev1 = g.partial(1, step / 2), prev2 = m2;
  for (int k = 1; k < 100000; ++k) {
    const double b = (k + 0.5) * step, c = k * step;
    const double n0 = g.partial(0, b), n1 = g.partial(1, b), n2 = g.partial(2, b);
    const double p = n0 - prev0;  // one side
    if (p > 0) rate -= 2.0 * p * std::log2(p);
    dist += 2.0 * ((n2 - prev2) - 2.0 * c * (n1 - prev1) + c * c * p);
    prev0 = n0, prev1 = n1, prev2 = n2;
    if (0.5 - n0 < 1e-14) break;
  }
  return {std::max(rate, 0.0), std::clamp(dist, 0.0, 1.0)};
}

struct Table {
  Table() {
    values.resize(kShapes.size() * kSteps);
    for (size_t s = 0; s < kShapes.size(); ++s) {
      Ggd g(kShapes[s]);
      entropy[s] = g.entropy_bits();
      for (int i = 0; i < kSteps; ++i) {
        values[s * kSteps + i] = exact_rate_distortion(g, std::exp2(kMinLog2Step + i * kLog2StepDelta));
      }
    }
  }
  std::vector<RateDistortion> values;
  std::array<double, kShapes.size()> entropy{};
};

const Table& table() {
  static const Table t;
  return t;
}

RateDistortion at_shape(size_t s, double log2_step) {
  const Table& t = table();
  if (log2_step <= kMinLog2Step) {
    // High resolution: R = h - log2 q, D = q^2 / 12.
    return {std::max(0.0, t.entropy[s] - log2_step), std::exp2(2.0 * log2_step) / 12.0};
  }
  if (log2_step >= kMaxLog2Step) return t.values[s * kSteps + kSteps - 1];
  const double pos = (log2_step - kMinLog2Step) / kLog2StepDelta;
  const int i = std::min(static_cast<int>(pos), kSteps - 2);
  const double f = pos - i;
  const RateDistortion& a = t.values[s * kSteps + i];
  const RateDistortion& b = t.values[s * kSteps + i + 1];
  // Distortion interpolates in the log domain (it spans decades).
  return {a.rate + f * (b.rate - a.rate),
          std::exp(std::log(std::max(a.distortion, 1e-300)) * (1 - f) + std::log(std::max(b.distortion, 1e-300)) * f)};
}

double moment_ratio(double nu) {
  const double g1 = std::tgamma(1.0 / nu), g2 = std::tgamma(2.0 / nu), g3 = std::tgamma(3.0 / nu);
  return g2 * g2 / (g1 * g3);
}

}  // namespace

GgdFit fit_ggd_from_moments(double sum_abs, double sum_sq, double n) {
  GgdFit fit;
  if (n <= 0 || sum_sq <= 0) return fit;
  fit.sigma = std::sqrt(sum_sq / n);
  const double ratio = (sum_abs / n) * (sum_abs / n) / (sum_sq / n);
  // moment_ratio increases with nu: bisection on [0.3, 2.5].
  double lo = kShapes.front(), hi = kShapes.back();
  if (ratio <= moment_ratio(lo)) {
    fit.shape = lo;
  } else if (ratio >= moment_ratio(hi)) {
    fit.shape = hi;
  } else {
    for (int i = 0; i < 50; ++i) {
      const double mid = 0.5 * (lo + hi);
      (moment_ratio(mid) < ratio ? lo : hi) = mid;
    }
    fit.shape = 0.5 * (lo + hi);
  }
  return fit;
}

GgdFit fit_ggd(std::span<const float> values, size_t stride) {
  double sa = 0, sq = 0;
  size_t n = 0;
  for (size_t i = 0; i < values.size(); i += stride, ++n) {
    const double v = values[i];
    sa += std::abs(v);
    sq += v * v;
  }
  return fit_ggd_from_moments(sa, sq, static_cast<double>(n));
}

RateDistortion ggd_rate_distortion(double shape, double log2_step_over_sigma) {
  shape = std::clamp(shape, kShapes.front(), kShapes.back());
  size_t s = 0;
  while (s + 2 < kShapes.size() && kShapes[s + 1] < shape) ++s;
  const double f = (shape - kShapes[s]) / (kShapes[s + 1] - kShapes[s]);
  const RateDistortion a = at_shape(s, log2_step_over_sigma), b = at_shape(s + 1, log2_step_over_sigma);
  return {a.rate + f * (b.rate - a.rate), a.distortion + f * (b.distortion - a.distortion)};
}

}  // namespace meshseq::codec
