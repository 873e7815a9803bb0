// Model-based bit allocation (paper section 4, eq. 7-9): the quantizer
// steps of all subbands of a GOF (LF and each HF level, each of x, y, z)
// that minimise the reconstruction MSE for a target rate, or the rate for a
// target MSE, from generalized Gaussian models of the coefficients.
//
// Reconstruction MSE as a weighted sum of subband MSEs. The (2,0) lifting
// is not orthogonal: an error in a coefficient reaches the reconstruction
// through the synthesis, whose basis function for an HF coefficient of level
// j is a hat of half-width s = 2^(j-1) (the coefficient's own frame, and the
// finer frames interpolated from it), and for an LF coefficient a hat of
// half-width 2^L. So with independent quantization errors
//     D = sum_b n_b w_b D_b,  w = 1 + 2 sum_{k=1}^{s-1} (1 - k/s)^2,
// n_b the number of coefficients of subband b (the four-tap prediction of
// the default profile has a cubic kernel instead of the hat; the hat's
// weights are kept, the rate control's measured corrections absorb the
// difference). The geometry compensation is an exact translation per cluster, undone by the
// decoder with the same vectors, so it does not change the MSE.
//
// The Lagrangian (eq. 8) separates: for a multiplier lambda every subband
// takes the step minimising w_b D_b(q) + lambda R_b(q); lambda is found by
// bisection so that the total rate (or distortion) meets the target (eq. 9).
// Rates are the GGD model's times a per-subband correction, the ratio of
// actual to modelled bits the encoder measured on earlier GOFs (the context
// coder does better than the zeroth-order entropy the model predicts).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "meshseq/codec/gof_coder.h"
#include "meshseq/codec/rate/rd_model.h"

namespace meshseq::codec {

struct SubbandModel {
  GgdFit fit;  // of the coefficients (LF: of their spatial differences)
  // Of what the entropy coder sees when a prediction precedes it (the
  // default profile's spatial DPCM): the rate comes from this, the
  // distortion from `fit` (closer to the truth than the residuals'
  // distribution, which ignores how DPCM errors spread to the neighbours).
  std::optional<GgdFit> rate_fit;
  double count = 0.0;       // coefficients of the subband in the chunk
  double weight = 1.0;      // synthesis weight w_b (open loop)
  double correction = 1.0;  // actual / modelled bits
  bool lf = false;          // LF: distortion q^2 / 12 (values spread far wider than q)
};

struct AllocationProblem {
  uint32_t levels = 0;
  // subbands[0..2]: LF x y z; subbands[3 + 3 (j - 1) + axis]: HF level j.
  std::vector<SubbandModel> subbands;
  double min_step = 0.0;  // keeps quantized values in range
};

struct Allocation {
  GofSteps steps;
  double bits = 0.0;        // modelled bits (with corrections)
  double distortion = 0.0;  // modelled sum of squared reconstruction errors
  std::vector<double> subband_bits;
  double lambda = 0.0;
};

// The synthesis weight of HF level j (j >= 1) or, with j = levels + 1 as the
// LF, of the LF.
double synthesis_weight(uint32_t level);

// One subband's choice at a multiplier: the step minimising
// w D(q) + lambda R(q) per coefficient, with the bits and the (weighted)
// distortion of the whole subband.
struct SubbandChoice {
  double step = 0.0, bits = 0.0, distortion = 0.0;
};
SubbandChoice choose_subband_step(const SubbandModel& m, double sigma, double lambda, double min_step);

Allocation allocate_for_lambda(const AllocationProblem& p, double lambda);

// The default profile's steps: one step sqrt(lambda) for every subband,
// scaled by w_b^-kWeightExponent (finer where the synthesis amplifies
// errors), with the same models for the bits and the error: as good as the
// per-subband search above, and unlike it not misled at low rates where the
// DPCM rate model is least exact (docs/DECISIONS.md, "Steps: one step scaled
// by the synthesis weights").
inline constexpr double kWeightExponent = 0.35;
Allocation allocate_weighted(const AllocationProblem& p, double lambda);

// What the allocation modelled for each subband of GOF g (the report of
// `meshseq info` and the 'M' chunk): `problem` the one `a` was allocated on
// (its rate corrections included), `steps` as coded.
std::vector<SubbandReport> subband_reports(uint32_t g, const AllocationProblem& problem, const GofSteps& steps,
                                           const Allocation& a);

// Solving for a target (eq. 9): any function giving the allocation at a
// multiplier, searched in log2 lambda from a hint.
using AllocationAt = std::function<Allocation(double lambda)>;
// The allocation whose modelled bits are closest to `target_bits` from below.
Allocation solve_for_rate(const AllocationAt& at, double target_bits, double lambda_hint);
// The allocation whose modelled distortion is closest to `target` from below.
Allocation solve_for_distortion(const AllocationAt& at, double target, double lambda_hint);

}  // namespace meshseq::codec
