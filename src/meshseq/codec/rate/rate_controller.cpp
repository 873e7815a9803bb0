#include "meshseq/codec/rate/rate_controller.h"

#include <algorithm>
#include <cmath>

namespace meshseq::codec {

RateController::RateController(const FileHeader& h, std::optional<double> target_bpvf, std::optional<double> target_kg,
                               bool two_pass)
    : h_(h), target_bpvf_(target_bpvf), target_kg_(target_kg), two_pass_(two_pass), corrections_(h.levels + 1, 1.0) {}

void RateController::start(uint64_t bytes_before_gofs, uint64_t extra_tail_bytes) {
  // lambda ~ distortion per bit ~ step^2: a first guess from the bounding box.
  const double diag = std::max(double{h_.bbox_diagonal}, 1e-30);
  lambda_hint_ = diag * diag * std::exp2(-20.0);
  // The plan's grid: lambda from diag^2 2^-44 to diag^2 2^-4 (steps from about
  // 2^-23 to 2^-3 of the diagonal).
  plan_lambda0_ = std::log2(diag * diag) - 44.0;
  if (target_bpvf_) {
    const double vf = static_cast<double>(h_.vertex_count) * h_.frame_count;
    // The tail: index (up to ~3 bytes per GOF) and trailer.
    const double tail =
        8.0 * (kChunkOverhead + kTrailerBytes + 4 + 3.0 * h_.gof_count() + static_cast<double>(extra_tail_bytes));
    total_bits_ = *target_bpvf_ * vf - 8.0 * static_cast<double>(bytes_before_gofs) - tail;
  }
}

void RateController::add_to_plan(const AllocationAt& at, double side_bits, double spread) {
  Planned x;
  for (int i = 0; i < kPlanSamples; ++i) {
    const Allocation a = at(std::exp2(plan_lambda0_ + i * kPlanStep));
    x.bits.push_back(a.bits);
    x.dist.push_back(a.distortion);
  }
  x.side_bits = side_bits;
  x.spread = spread;
  plan_.push_back(std::move(x));
  planned_spread_ += spread;
}

double RateController::at_lambda(const std::vector<double>& curve, double position) {
  position = std::clamp(position, 0.0, static_cast<double>(curve.size() - 1));
  const size_t i = std::min(static_cast<size_t>(position), curve.size() - 2);
  const double f = position - static_cast<double>(i);
  // Bits and distortion span decades: interpolate their logarithms.
  const double a = std::max(curve[i], 1e-300), b = std::max(curve[i + 1], 1e-300);
  return std::exp(std::log(a) * (1 - f) + std::log(b) * f);
}

double RateController::solve_position() const {
  // Rate falls and distortion grows along the curve: bisection.
  double side = 0;
  for (const Planned& x : plan_) side += x.side_bits;
  const double r = target_kg_ ? *target_kg_ / 100.0 : 0.0;
  double lo = 0.0, hi = kPlanSamples - 1.0;
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    double bits = 0, dist = 0;
    for (const Planned& x : plan_) bits += at_lambda(x.bits, mid), dist += at_lambda(x.dist, mid);
    const bool within = target_bpvf_ ? bits + side <= total_bits_ : dist <= r * r * planned_spread_;
    // Within a rate target: a smaller lambda may do; within an error target:
    // a larger one.
    if (within == target_bpvf_.has_value()) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  return target_bpvf_ ? hi : lo;
}

void RateController::plan() {
  const double position = solve_position();
  lambda_hint_ = std::exp2(plan_lambda0_ + position * kPlanStep);
  for (Planned& x : plan_) x.natural = at_lambda(target_bpvf_ ? x.bits : x.dist, position);
}

double RateController::calibration_lambda() const {
  if (calibration_lambda_ > 0) return calibration_lambda_;
  // The first GOF: the multiplier that meets its fair share on the model.
  const Planned& x = plan_.front();
  const double r = target_kg_ ? *target_kg_ / 100.0 : 0.0;
  const double frames = std::min<double>(h_.gof_size, h_.frame_count);
  const double target = target_bpvf_ ? total_bits_ * frames / h_.frame_count - x.side_bits : r * r * x.spread;
  double lo = 0.0, hi = kPlanSamples - 1.0;
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    const bool within = (target_bpvf_ ? at_lambda(x.bits, mid) : at_lambda(x.dist, mid)) <= target;
    if (within == target_bpvf_.has_value()) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  return std::exp2(plan_lambda0_ + (target_bpvf_ ? hi : lo) * kPlanStep);
}

void RateController::calibrate(double lambda, double coefficient_bits, double error) {
  calibration_lambda_ = lambda;
  Planned& x = plan_.back();
  const double position = position_of(lambda);
  const double bits = at_lambda(x.bits, position), dist = at_lambda(x.dist, position);
  const double rate_bias = bits > 0 && coefficient_bits > 0 ? std::clamp(coefficient_bits / bits, 0.05, 20.0) : 1.0;
  const double error_bias = dist > 0 && error > 0 ? std::clamp(error / dist, 0.05, 20.0) : 1.0;
  for (double& b : x.bits) b *= rate_bias;
  for (double& d : x.dist) d *= error_bias;
}

double RateController::target(uint32_t g, double side_bits, double spread) {
  const uint32_t gofs = h_.gof_count();
  const bool last = g + 1 == gofs;
  if (target_bpvf_) {
    const double remaining = total_bits_ - spent_bits_;
    if (last) return std::max(remaining, side_bits);
    if (!two_pass_) {
      // Paper: the budget of this GOF's frames out of what remains.
      const double frames_left = h_.frame_count - static_cast<double>(g) * h_.gof_size;
      const double frames = std::min<double>(h_.gof_size, frames_left);
      return std::max(remaining * frames / frames_left, side_bits);
    }
    double natural_left = 0, side_left = 0;
    for (size_t k = g; k < plan_.size(); ++k) natural_left += plan_[k].natural, side_left += plan_[k].side_bits;
    const double coefficient_bits = std::max(remaining - side_left, 0.0);
    const double share = natural_left > 0 ? plan_[g].natural / natural_left : 1.0 / (gofs - g);
    return side_bits + coefficient_bits * share;
  }
  const double r = *target_kg_ / 100.0;
  if (!two_pass_) {
    // Paper: keep the running KG error on target.
    const double target = r * r * (spread_done_ + spread) - error_done_;
    return std::max(target, 0.25 * r * r * spread);
  }
  const double remaining = r * r * planned_spread_ - error_done_;
  double natural_left = 0;
  for (size_t k = g; k < plan_.size(); ++k) natural_left += plan_[k].natural;
  const double share = natural_left > 0 ? plan_[g].natural / natural_left : 1.0 / (gofs - g);
  return std::max(remaining * share, 0.25 * plan_[g].natural);
}

AllocationProblem RateController::with_corrections(AllocationProblem p) const {
  for (size_t b = 0; b < p.subbands.size(); ++b) p.subbands[b].correction = corrections_[b < 3 ? 0 : 1 + (b - 3) / 3];
  return p;
}

Allocation RateController::allocate(const AllocationAt& at, double target, double side_bits) {
  Allocation a = target_bpvf_ ? solve_for_rate(at, std::max(target - side_bits, 0.0), lambda_hint_)
                              : solve_for_distortion(at, target / distortion_correction_, lambda_hint_);
  lambda_hint_ = a.lambda;
  return a;
}

void RateController::learn(const Allocation& a, const GofPayload& g, double actual_error) {
  // Damped: one GOF's ratio is noisy.
  auto update = [](double& c, double model, double actual) {
    if (model < 256.0) return;  // too little to learn from
    c = std::clamp(c * std::pow(actual / model, 0.7), 0.05, 20.0);
  };
  const auto level_bits = [&](size_t level) {
    double s = 0;
    for (size_t axis = 0; axis < 3; ++axis) s += a.subband_bits[level == 0 ? axis : 3 + 3 * (level - 1) + axis];
    return s;
  };
  update(corrections_[0], level_bits(0), 8.0 * static_cast<double>(g.lf_bytes));
  for (size_t j = 0; j < g.hf_bytes.size(); ++j) {
    update(corrections_[j + 1], level_bits(j + 1), 8.0 * static_cast<double>(g.hf_bytes[j]));
  }
  // The modelled distortion carries no correction (the rates do).
  if (a.distortion > 0 && actual_error > 0) {
    distortion_correction_ = std::clamp(actual_error / a.distortion, 0.05, 20.0);
  }
}

bool RateController::acceptable(double actual, double target, bool last) const {
  const double tolerance = target_bpvf_ ? (last ? 0.01 : 0.03) : (last ? 0.03 : 0.06);
  // The last GOF's miss is the file's: for a rate, 0.5 % of the file's budget
  // is close enough however small the GOF.
  if (target_bpvf_ && last && std::abs(actual - target) <= 0.005 * total_bits_) return true;
  return std::abs(actual - target) <= tolerance * target;
}

void RateController::commit(double chunk_bits, double spread, double error) {
  spent_bits_ += chunk_bits;
  spread_done_ += spread;
  error_done_ += error;
}

}  // namespace meshseq::codec
