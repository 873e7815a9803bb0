// Rate control across GOFs for --bpvf and --kg.
//
// Paper profile ("budget per GOF in scan-based mode"): one pass; every GOF
// gets the rate budget of its frames from what remains (--bpvf), or the error
// that keeps the running KG error on target (--kg), and the allocation of
// section 4 spends it inside the GOF.
//
// Default profile: two passes. Equal budgets per GOF starve the GOFs with the
// most motion (docs/DECISIONS.md, "Rate control across GOFs"): the
// rate-distortion optimum over the sequence has one Lagrange multiplier
// lambda for all GOFs. The first pass reads the
// sequence once more (still one GOF in memory) and keeps every GOF's
// modelled bits and error as functions of lambda, each calibrated by coding
// the GOF once at a reference multiplier (the models' bias differs between
// GOFs: the first one codes its frame 0 without temporal reference, the last
// is short). It finds the lambda that meets the target over the whole
// sequence; the second pass codes each GOF to the share of what remains that
// its bits (or error) at that lambda represent among the GOFs still to code,
// so earlier misses are absorbed and the last GOF takes exactly what is left.
//
// A GOF coded to a target is coded again when it misses by more than a
// tolerance (code_to_target()): first with the model corrected by what the
// attempt cost (per-level rate corrections, a distortion correction), then
// by the secant through the attempts, inside their bracket once two attempts
// straddle the target; an error target that proves out of reach (a floor
// that finer steps cannot lower) is given up for the attempt of least
// D + lambda R.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "meshseq/codec/format/container.h"
#include "meshseq/codec/gof_encoder.h"
#include "meshseq/codec/rate/allocation.h"

namespace meshseq::codec {

class RateController {
 public:
  // Exactly one of target_bpvf and target_kg is set.
  RateController(const FileHeader& h, std::optional<double> target_bpvf, std::optional<double> target_kg,
                 bool two_pass);

  bool two_pass() const { return two_pass_; }

  // Everything written before the first GOF chunk (preamble, header,
  // connectivity), and the bytes after the index known in advance (the
  // optional 'M' chunk).
  void start(uint64_t bytes_before_gofs, uint64_t extra_tail_bytes = 0);

  // Quantizes, codes and reconstructs the GOF at hand with given steps.
  using CodeAt = std::function<CodedGof(const GofSteps& steps)>;

  // First pass (two-pass only): one call per GOF, in order, then plan().
  // Samples the GOF's modelled bits and error over the plan's multipliers
  // and calibrates them by coding it once.
  void plan_gof(const AllocationProblem& problem, double side_bits, double spread, const CodeAt& code);
  void plan();

  // The attempt kept for a GOF: its coding, and the allocation (and the
  // problem, rate corrections included) that chose its steps.
  struct Attempt {
    CodedGof coded;
    Allocation allocation;
    AllocationProblem problem;
  };
  // Codes GOF g to its target: `problem` its allocation problem, `side_bits`
  // what its chunk spends besides the coefficients, `spread` the KG error's
  // denominator over its frames.
  Attempt code_to_target(uint32_t g, const AllocationProblem& problem, double side_bits, double spread,
                         const CodeAt& code);
  // The GOF's coding as kept (in order).
  void commit(double chunk_bits, double spread, double error);
  // GOF encodings by code_to_target(), retries included.
  uint32_t attempts() const { return attempts_; }

 private:
  static constexpr int kMaxAttempts = 3;
  // The last GOF takes what remains of the budget, so the file's rate
  // depends on it alone: it may try up to kMaxAttemptsLast times, and so may
  // a GOF whose best attempt still misses by more than kFarMiss (which would
  // leave too little, or too much, to the GOFs after it).
  static constexpr int kMaxAttemptsLast = 8;
  static constexpr double kFarMiss = 0.1;
  // `at` is sampled on a grid of multipliers (kPlanSamples, kPlanStep apart).
  static constexpr int kPlanSamples = 21;
  static constexpr double kPlanStep = 2.0;  // octaves of lambda

  bool rate_mode() const { return target_bpvf_.has_value(); }
  // The profile's allocation (allocation.h) of `problem`, which must outlive it.
  AllocationAt allocation_at(const AllocationProblem& problem) const;
  void add_to_plan(const AllocationAt& at, double side_bits, double spread);
  // The multiplier to calibrate a GOF at, and what coding it there gave
  // (bits of its coefficient streams, error).
  double calibration_lambda() const;
  void calibrate(double lambda, double coefficient_bits, double error);
  // The target of GOF g: bits of its chunk (--bpvf) or its squared error (--kg).
  double target(uint32_t g, double side_bits, double spread);
  // The problem with the rate corrections learnt so far.
  AllocationProblem with_corrections(AllocationProblem p) const;
  // Solves for `target` with `at` (which must apply with_corrections()).
  Allocation allocate(const AllocationAt& at, double target, double side_bits);
  // Learns from one attempt: modelled against actual bits per level, and error.
  void learn(const Allocation& a, const GofPayload& g, double actual_error);
  bool acceptable(double actual, double target, bool last) const;
  // The curve position (fractional sample index) at which the planned GOFs
  // together meet the target.
  double solve_position() const;
  template <typename Within>
  double search_plan(Within&& within) const;
  double position_of(double lambda) const { return (std::log2(lambda) - plan_lambda0_) / kPlanStep; }

  const FileHeader& h_;
  std::optional<double> target_bpvf_, target_kg_;
  bool two_pass_;
  std::vector<double> corrections_;  // per level, 0 = LF
  double distortion_correction_ = 1.0;
  double lambda_hint_ = 0.0;  // the multiplier of the previous GOF (two-pass: the planned one)
  double total_bits_ = 0.0, spent_bits_ = 0.0;
  double spread_done_ = 0.0, error_done_ = 0.0;
  uint32_t attempts_ = 0;

  struct Planned {
    std::vector<double> bits, dist;  // at log2 lambda = plan_lambda0_ + i * kPlanStep, calibrated
    double side_bits = 0, spread = 0;
    double natural = 0;  // bits (or distortion) at the planned lambda
  };
  // Interpolated (in log2 lambda) modelled bits or distortion of a plan entry.
  static double at_lambda(const std::vector<double>& curve, double position);
  double plan_lambda0_ = 0.0;
  std::vector<Planned> plan_;
  double planned_spread_ = 0.0;
  double calibration_lambda_ = 0.0;
};

}  // namespace meshseq::codec
