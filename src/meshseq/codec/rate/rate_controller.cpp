#include "meshseq/codec/rate/rate_controller.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "meshseq/codec/rate/search.h"

namespace meshseq::codec {
namespace {

// An error that falls by less than this many octaves per octave of the
// multiplier, over at least one octave, has reached a floor (at high
// resolution it falls by about one; over shorter moves the attempts' noise
// decides).
constexpr double kErrorFloorElasticity = 0.25;

// An attempt as the search sees it: log2 of its multiplier and of what it
// gave (bits or error).
using Tried = std::pair<double, double>;

// The next multiplier (log2) after the attempts `tried` for `log_target`:
// Newton with the model's slope (`value_at(lambda)`: the model's bits or
// error) after one attempt, then the secant through the last two, and once
// two attempts with the frozen mapping bracket the target, the secant inside
// the bracket, kept away from its ends. This converges whatever the models'
// bias on the GOF.
template <typename ValueAt>
double next_log_lambda(const std::vector<Tried>& tried, double log_target, bool rate_mode, ValueAt&& value_at) {
  // The bracket among the attempts with the frozen mapping (all but the
  // first): the latest attempt on either side of the target (once there is a
  // bracket every attempt falls inside it, so this is the tightest).
  std::optional<Tried> under, over;
  for (size_t k = 1; k < tried.size(); ++k) (tried[k].second < log_target ? under : over) = tried[k];
  if (under && over && under->first != over->first) {
    const double f = (log_target - under->second) / (over->second - under->second);
    return under->first + std::clamp(f, 0.1, 0.9) * (over->first - under->first);
  }
  double slope;
  if (tried.size() == 1) {
    const double l0 = tried[0].first;
    slope = std::log2(std::max(value_at(std::exp2(l0 + 0.5)), 1e-300)) -
            std::log2(std::max(value_at(std::exp2(l0 - 0.5)), 1e-300));
  } else {
    const auto& [l1, v1] = tried[tried.size() - 2];
    const auto& [l2, v2] = tried.back();
    slope = l2 != l1 ? (v2 - v1) / (l2 - l1) : 0.0;
  }
  if (rate_mode ? slope >= -1e-3 : slope <= 1e-3) slope = rate_mode ? -0.3 : 1.0;
  return tried.back().first + std::clamp((log_target - tried.back().second) / slope, -8.0, 8.0);
}

// An error target out of reach: the last two attempts stay above it and the
// error hardly falls with the multiplier. (The last GOF of a sequence whose
// length is not a multiple of 2^L has no LF frame of its own, and its frame 0
// keeps the error of the previous chunk's LF step, which the open-loop
// prediction spreads to every frame: finer steps would only spend bits.)
bool reached_error_floor(const std::vector<Tried>& tried, double log_target) {
  if (tried.size() < 2) return false;
  const auto& [l1, v1] = tried[tried.size() - 2];
  const auto& [l2, v2] = tried.back();
  return v1 > log_target && v2 > log_target && l1 - l2 >= 1.0 && v1 - v2 < kErrorFloorElasticity * (l1 - l2);
}

}  // namespace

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

// Rate falls and distortion grows along the plan's curves: a rate target is
// met from some position on (large multipliers), an error target up to one.
// `within(position)` says whether the target is met there.
template <typename Within>
double RateController::search_plan(Within&& within) const {
  const double low = 0.0, high = kPlanSamples - 1.0;
  const bool rate = target_bpvf_.has_value();
  return bisect(rate ? high : low, rate ? low : high, 40, 0.0,
                [&](double position) { return within(position) ? Probe::kInside : Probe::kOutside; });
}

double RateController::solve_position() const {
  double side = 0;
  for (const Planned& x : plan_) side += x.side_bits;
  const double r = target_kg_ ? *target_kg_ / 100.0 : 0.0;
  return search_plan([&](double position) {
    double bits = 0, dist = 0;
    for (const Planned& x : plan_) bits += at_lambda(x.bits, position), dist += at_lambda(x.dist, position);
    return target_bpvf_ ? bits + side <= total_bits_ : dist <= r * r * planned_spread_;
  });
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
  const double position =
      search_plan([&](double p) { return (target_bpvf_ ? at_lambda(x.bits, p) : at_lambda(x.dist, p)) <= target; });
  return std::exp2(plan_lambda0_ + position * kPlanStep);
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

AllocationAt RateController::allocation_at(const AllocationProblem& problem) const {
  // The paper's allocation chooses every subband's step; the default
  // profile's scales one step by the synthesis weights (allocation.h).
  if (h_.profile == Profile::kPaper) return [&problem](double lambda) { return allocate_for_lambda(problem, lambda); };
  return [&problem](double lambda) { return allocate_weighted(problem, lambda); };
}

void RateController::plan_gof(const AllocationProblem& problem, double side_bits, double spread, const CodeAt& code) {
  const AllocationAt at = allocation_at(problem);
  add_to_plan(at, side_bits, spread);
  const Allocation a = at(calibration_lambda());
  const CodedGof c = code(a.steps);
  calibrate(a.lambda, c.bits() - side_bits, c.error);
}

RateController::Attempt RateController::code_to_target(uint32_t g, const AllocationProblem& problem, double side_bits,
                                                       double spread, const CodeAt& code) {
  const bool last = g + 1 == h_.gof_count();
  const double target = this->target(g, side_bits, spread);
  const double log_target = std::log2(std::max(target, 1e-300));
  // The attempt closest to the target, and (error targets) the one of least
  // D + lambda R at the multiplier of the GOFs before (two-pass: the planned
  // one), kept when the target proves out of reach.
  std::optional<Attempt> closest, cheapest;
  double best_miss = INFINITY, best_cost = INFINITY;
  double lambda_ref = g > 0 || two_pass_ ? lambda_hint_ : 0.0;
  bool out_of_reach = false;
  std::vector<Tried> tried;
  // From the second attempt on the rate corrections stay those learnt from
  // the first, so that the attempts share one mapping from multiplier to
  // steps and a bracket stays a bracket.
  std::optional<AllocationProblem> frozen;
  for (int attempt = 0; attempt < kMaxAttemptsLast; ++attempt) {
    if (attempt == 1) frozen = with_corrections(problem);
    const AllocationProblem corrected = frozen ? *frozen : with_corrections(problem);
    const AllocationAt at = allocation_at(corrected);
    Allocation a;
    if (tried.empty()) {
      a = allocate(at, target, side_bits);
    } else if (out_of_reach) {
      a = at(lambda_ref);
    } else {
      const auto value_at = [&](double lambda) {
        const Allocation x = at(lambda);
        return rate_mode() ? x.bits + side_bits : x.distortion;
      };
      a = at(std::exp2(next_log_lambda(tried, log_target, rate_mode(), value_at)));
    }
    CodedGof coded = code(a.steps);
    ++attempts_;
    learn(a, coded.payload, coded.error);
    const double actual = rate_mode() ? coded.bits() : coded.error;
    tried.push_back({std::log2(a.lambda), std::log2(std::max(actual, 1e-300))});
    if (lambda_ref <= 0.0) lambda_ref = a.lambda;
    const double cost = coded.error + lambda_ref * coded.bits();
    const bool is_closest = std::abs(actual - target) < best_miss;
    const bool is_cheapest = !rate_mode() && cost < best_cost;
    if (is_closest || is_cheapest) {
      Attempt kept{std::move(coded), a, corrected};
      if (is_closest && is_cheapest) cheapest = kept;
      if (is_closest) {
        best_miss = std::abs(actual - target);
        closest = std::move(kept);
      } else {
        cheapest = std::move(kept);
      }
      if (is_cheapest) best_cost = cost;
    }
    if (acceptable(actual, target, last) || out_of_reach) break;
    if (!rate_mode() && reached_error_floor(tried, log_target)) {
      // One more attempt at the reference multiplier (unless one was near
      // it), then the cheapest of all.
      out_of_reach = true;
      bool near = false;
      for (const Tried& t : tried) near = near || std::abs(t.first - std::log2(lambda_ref)) < 0.25;
      if (near) break;
      continue;
    }
    // Other GOFs stop after kMaxAttempts unless they missed by far.
    if (!last && attempt + 1 >= kMaxAttempts && best_miss <= kFarMiss * target) break;
  }
  return out_of_reach && cheapest ? std::move(*cheapest) : std::move(*closest);
}

}  // namespace meshseq::codec
