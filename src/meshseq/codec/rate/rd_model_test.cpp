#include "meshseq/codec/rate/rd_model.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <vector>

namespace meshseq::codec {
namespace {

// Empirical rate (zeroth-order entropy) and MSE of quantizing samples.
RateDistortion measure(const std::vector<double>& x, double step) {
  std::map<long, size_t> hist;
  double err = 0;
  for (double v : x) {
    const long k = std::lround(v / step);
    ++hist[k];
    err += (v - k * step) * (v - k * step);
  }
  double h = 0;
  for (auto& [k, n] : hist) {
    const double p = double(n) / x.size();
    h -= p * std::log2(p);
  }
  return {h, err / x.size()};
}

TEST(RdModel, MatchesMonteCarloForLaplacianAndGaussian) {
  std::mt19937_64 rng(1);
  std::vector<double> lap(400000), gau(400000);
  std::exponential_distribution<double> e(std::sqrt(2.0));  // unit-variance Laplacian
  std::normal_distribution<double> n(0, 1);
  for (auto& v : lap) v = (rng() & 1 ? 1 : -1) * e(rng);
  for (auto& v : gau) v = n(rng);
  for (double log2_step : {-2.0, -0.5, 0.0, 1.0, 2.0}) {
    for (auto [shape, data] : {std::pair{1.0, &lap}, std::pair{2.0, &gau}}) {
      const RateDistortion m = ggd_rate_distortion(shape, log2_step);
      const RateDistortion s = measure(*data, std::exp2(log2_step));
      EXPECT_NEAR(m.rate, s.rate, 0.01 + 0.01 * s.rate) << shape << " " << log2_step;
      EXPECT_NEAR(m.distortion, s.distortion, 0.03 * s.distortion) << shape << " " << log2_step;
    }
  }
}

TEST(RdModel, MonotoneAndContinuousWithHighResolution) {
  for (double shape : {0.3, 0.55, 1.0, 1.6, 2.5}) {
    double prev_r = 1e9, prev_d = 0;
    for (double l = -6; l <= 9; l += 0.0625) {
      const RateDistortion rd = ggd_rate_distortion(shape, l);
      EXPECT_LE(rd.rate, prev_r + 1e-9) << shape << " " << l;
      EXPECT_GE(rd.distortion, prev_d - 1e-12) << shape << " " << l;
      EXPECT_LE(rd.distortion, 1.0 + 1e-9);
      prev_r = rd.rate, prev_d = rd.distortion;
    }
    // Across the table's lower edge the high-resolution formulas take over
    // without a jump.
    const RateDistortion in = ggd_rate_distortion(shape, -3.99), out = ggd_rate_distortion(shape, -4.01);
    EXPECT_NEAR(in.rate, out.rate, 0.03) << shape;
    EXPECT_NEAR(in.distortion / out.distortion, 1.0, 0.05) << shape;
  }
}

TEST(RdModel, FitRecoversShape) {
  std::mt19937_64 rng(2);
  std::vector<float> lap(200000), gau(200000);
  std::exponential_distribution<double> e(1.0);
  std::normal_distribution<double> n(0, 3);
  for (auto& v : lap) v = static_cast<float>((rng() & 1 ? 1 : -1) * e(rng));
  for (auto& v : gau) v = static_cast<float>(n(rng));
  EXPECT_NEAR(fit_ggd(lap).shape, 1.0, 0.05);
  EXPECT_NEAR(fit_ggd(gau).shape, 2.0, 0.1);
  EXPECT_NEAR(fit_ggd(gau).sigma, 3.0, 0.05);
}

}  // namespace
}  // namespace meshseq::codec
