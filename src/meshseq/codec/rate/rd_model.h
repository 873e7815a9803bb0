// Rate and distortion of a uniform scalar quantizer on a generalized
// Gaussian source (paper section 4 and its references [7, 9]).
//
// A subband's coefficients are modelled as a generalized Gaussian (GGD) of
// standard deviation sigma and shape nu (nu = 2 Gaussian, 1 Laplacian,
// smaller: peakier with heavier tails), estimated from the data by moment
// matching. For a mid-tread uniform quantizer of step q (reconstruction at
// k q, the decoder's rule) the model gives
//   R(q): bits per coefficient (zeroth-order entropy of the quantized source)
//   D(q): mean squared error per coefficient
// computed exactly from the GGD (incomplete gamma functions) on a table of
// (nu, log2(q / sigma)) built once, interpolated between its nodes, with the
// high-resolution formulas (R = h - log2 q, D = q^2 / 12) below its range.
#pragma once

#include <span>

namespace meshseq::codec {

struct GgdFit {
  double sigma = 0.0;  // standard deviation (about 0: the mean is not removed)
  double shape = 2.0;  // nu
};

// Moment-matching estimate: nu solves (E|x|)^2 / E[x^2] = G(2/nu)^2 /
// (G(1/nu) G(3/nu)), clamped to the table's range [0.3, 2.5].
GgdFit fit_ggd(std::span<const float> values, size_t stride = 1);
// From the sums sum|x|, sum x^2 over n values.
GgdFit fit_ggd_from_moments(double sum_abs, double sum_sq, double n);

struct RateDistortion {
  double rate = 0.0;        // bits per coefficient
  double distortion = 0.0;  // MSE per coefficient, in units of sigma^2
};

// R and D/sigma^2 at log2(q / sigma) for shape nu.
RateDistortion ggd_rate_distortion(double shape, double log2_step_over_sigma);

}  // namespace meshseq::codec
