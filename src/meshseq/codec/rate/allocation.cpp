#include "meshseq/codec/rate/allocation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "meshseq/codec/rate/search.h"

namespace meshseq::codec {
namespace {

constexpr double kGridDelta = 0.0625;  // log2 step resolution of the search

}  // namespace

// Bits and (weighted) distortion per coefficient of subband m at step q.
// With DPCM (rate_fit), the residual's spread is at least a fraction of the
// step: the prediction comes from decoded neighbours, whose quantization
// errors reach it (1/36 ~ the error variance of a mean of three
// neighbours), errors that cannot exceed the values themselves (with steps
// far above the values everything decodes to zero, without noise).
SubbandChoice model_at(const SubbandModel& m, double sigma, double q) {
  const double l = std::log2(q);
  const RateDistortion rd = ggd_rate_distortion(m.fit.shape, l - std::log2(std::max(sigma, 1e-30)));
  const double d = m.lf ? q * q / 12.0 : rd.distortion * sigma * sigma;
  double r = rd.rate;
  if (m.rate_fit) {
    constexpr double kKappa = 1.0 / 36.0;
    const double noise = std::min(q * q, sigma * sigma);
    const double spread = std::sqrt(m.rate_fit->sigma * m.rate_fit->sigma + kKappa * noise);
    r = ggd_rate_distortion(m.rate_fit->shape, l - std::log2(spread)).rate;
  }
  return {q, r * m.correction, m.weight * d};
}

// A search on a log2 grid around sigma (convexity is not guaranteed at low
// rates).
SubbandChoice choose_subband_step(const SubbandModel& m, double sigma, double lambda, double min_step) {
  SubbandChoice best;
  if (m.count <= 0) {
    best.step = std::max(min_step, 1.0);
    return best;
  }
  if (sigma <= 0 && !m.lf) {
    // A constant-zero subband: the coarsest step costs nothing.
    best.step = std::max(min_step, 1.0);
    return best;
  }
  const double log_sigma = std::log2(std::max(sigma, 1e-30));
  double best_cost = std::numeric_limits<double>::infinity();
  const double lo = std::max(log_sigma - 10.0, std::log2(std::max(min_step, 1e-30)));
  for (double l = lo; l <= log_sigma + 8.0; l += kGridDelta) {
    const SubbandChoice c = model_at(m, sigma, std::exp2(l));
    const double cost = c.distortion + lambda * c.bits;
    if (cost < best_cost) {
      best_cost = cost;
      best = {c.step, c.bits * m.count, c.distortion * m.count};
    }
  }
  return best;
}

double synthesis_weight(uint32_t level) {
  const uint32_t s = level == 0 ? 1 : 1u << (level - 1);
  double w = 1.0;
  for (uint32_t k = 1; k < s; ++k) {
    const double h = 1.0 - static_cast<double>(k) / s;
    w += 2.0 * h * h;
  }
  return w;
}

Allocation allocate_for_lambda(const AllocationProblem& p, double lambda) {
  Allocation a;
  a.lambda = lambda;
  a.steps.hf.assign(p.levels, {1.0f, 1.0f, 1.0f});
  a.subband_bits.assign(p.subbands.size(), 0.0);
  auto take = [&](size_t index, const SubbandChoice& c) {
    a.bits += c.bits;
    a.distortion += c.distortion;
    a.subband_bits[index] = c.bits;
  };
  for (int axis = 0; axis < 3; ++axis) {
    const SubbandModel& m = p.subbands[static_cast<size_t>(axis)];
    const SubbandChoice c = choose_subband_step(m, m.fit.sigma, lambda, p.min_step);
    a.steps.lf[axis] = static_cast<float>(c.step);
    take(static_cast<size_t>(axis), c);
  }
  for (uint32_t j = p.levels; j >= 1; --j) {
    for (int axis = 0; axis < 3; ++axis) {
      const size_t index = 3 + 3 * (j - 1) + static_cast<size_t>(axis);
      const SubbandModel& m = p.subbands[index];
      const SubbandChoice c = choose_subband_step(m, m.fit.sigma, lambda, p.min_step);
      a.steps.hf[j - 1][axis] = static_cast<float>(c.step);
      take(index, c);
    }
  }
  return a;
}

Allocation allocate_weighted(const AllocationProblem& p, double lambda) {
  Allocation a;
  a.lambda = lambda;
  a.steps.hf.assign(p.levels, {1.0f, 1.0f, 1.0f});
  a.subband_bits.assign(p.subbands.size(), 0.0);
  const double base = std::sqrt(lambda);
  for (size_t b = 0; b < p.subbands.size(); ++b) {
    const SubbandModel& m = p.subbands[b];
    const double q = std::max(base * std::pow(m.weight, -kWeightExponent), p.min_step);
    const SubbandChoice c = model_at(m, m.fit.sigma, q);
    if (b < 3) {
      a.steps.lf[b] = static_cast<float>(q);
    } else {
      a.steps.hf[(b - 3) / 3][(b - 3) % 3] = static_cast<float>(q);
    }
    a.subband_bits[b] = c.bits * m.count;
    a.bits += a.subband_bits[b];
    a.distortion += c.distortion * m.count;
  }
  return a;
}

std::vector<SubbandReport> subband_reports(uint32_t g, const AllocationProblem& problem, const GofSteps& steps,
                                           const Allocation& a) {
  std::vector<SubbandReport> out;
  for (size_t b = 0; b < problem.subbands.size(); ++b) {
    const SubbandModel& m = problem.subbands[b];
    SubbandReport s;
    s.gof = g;
    s.level = b < 3 ? 0 : static_cast<uint32_t>(1 + (b - 3) / 3);
    s.axis = static_cast<uint32_t>(b % 3);
    s.sigma = m.fit.sigma;
    s.shape = m.fit.shape;
    if (m.rate_fit) s.rate_sigma = m.rate_fit->sigma, s.rate_shape = m.rate_fit->shape;
    s.step = s.level == 0 ? steps.lf[s.axis] : steps.hf[s.level - 1][s.axis];
    s.predicted_bits = a.subband_bits[b];
    s.correction = m.correction;
    out.push_back(s);
  }
  return out;
}

namespace {

// Brackets the target by steps of 4 octaves from the hint, then bisects in
// log2 lambda. `value` increases with lambda for distortion and decreases for
// rate; the result is the best allocation within the target (or the closest
// one when none is).
Allocation solve(const AllocationAt& at, double (*value)(const Allocation&), double target, bool increasing,
                 double lambda_hint) {
  auto within = [&](const Allocation& a) { return value(a) <= target; };
  double lo = std::log2(std::max(lambda_hint, 1e-300)), hi = lo;
  Allocation a_lo = at(std::exp2(lo));
  // Find lo (inside the target for rate: large lambda; for distortion: small).
  const double away = increasing ? -4.0 : 4.0;
  Allocation a_hi = a_lo;
  if (within(a_lo)) {
    // Move towards the target boundary.
    for (int i = 0; i < 64; ++i) {
      hi = lo - away;
      a_hi = at(std::exp2(hi));
      if (!within(a_hi)) break;
      lo = hi, a_lo = a_hi;
    }
    if (within(a_hi)) return a_hi;  // the whole range is within
  } else {
    for (int i = 0; i < 64; ++i) {
      hi = lo, a_hi = a_lo;
      lo = lo + away;
      a_lo = at(std::exp2(lo));
      if (within(a_lo)) break;
    }
    if (!within(a_lo)) return a_lo;  // unreachable target: the closest
  }
  // a_lo is within, a_hi is not.
  bisect(lo, hi, 40, 1e-3, [&](double mid) {
    Allocation m = at(std::exp2(mid));
    if (!within(m)) return Probe::kOutside;
    a_lo = std::move(m);
    return value(a_lo) > target * 0.998 ? Probe::kDone : Probe::kInside;
  });
  return a_lo;
}

double bits_of(const Allocation& a) { return a.bits; }
double distortion_of(const Allocation& a) { return a.distortion; }

}  // namespace

Allocation solve_for_rate(const AllocationAt& at, double target_bits, double lambda_hint) {
  return solve(at, bits_of, target_bits, false, lambda_hint);
}

Allocation solve_for_distortion(const AllocationAt& at, double target, double lambda_hint) {
  return solve(at, distortion_of, target, true, lambda_hint);
}

}  // namespace meshseq::codec
