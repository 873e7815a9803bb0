#include "meshseq/codec/klt_encoder.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>

namespace meshseq::codec {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Trajectories Y = sum_k s_k u_k w_k^T + noise (3n x V), u and w random
// orthonormal columns.
Trajectories low_rank(uint32_t n, uint32_t vertices, const std::vector<double>& singular, double noise, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  const Eigen::Index rows = 3 * Eigen::Index{n}, k = static_cast<Eigen::Index>(singular.size());
  MatrixXd u = MatrixXd::NullaryExpr(rows, k, [&] { return normal(rng); });
  MatrixXd w = MatrixXd::NullaryExpr(vertices, k, [&] { return normal(rng); });
  u = Eigen::HouseholderQR<MatrixXd>(u).householderQ() * MatrixXd::Identity(rows, k);
  w = Eigen::HouseholderQR<MatrixXd>(w).householderQ() * MatrixXd::Identity(vertices, k);
  MatrixXd y = u * Eigen::Map<const VectorXd>(singular.data(), k).asDiagonal() * w.transpose();
  y += MatrixXd::NullaryExpr(rows, vertices, [&] { return noise * normal(rng); });
  Trajectories t;
  t.resize(n, vertices);
  std::copy(y.data(), y.data() + y.size(), t.values.begin());
  return t;
}

// The step at which the analysis keeps `wanted` vectors.
double step_keeping(const WindowAnalysis& all, uint32_t wanted) {
  // candidate_count(): sqrt(e_k / V) >= 0.2 step for the first `wanted`.
  const double e = all.energy[wanted - 1], next = wanted < all.count ? all.energy[wanted] : 0.0;
  return 5.0 * std::sqrt(std::sqrt(e * next > 0 ? e * next : e * 0.25) / all.vertices);
}

// What the encoder relies on: energies are the eigenvalues of Y Y^T, the
// vectors kept are orthonormal eigenvectors, and where an eigenvalue stands
// apart its vector is the one Eigen's full solver finds (up to sign).
void expect_eigenpairs(const Trajectories& y, const WindowAnalysis& a) {
  const Eigen::Map<const MatrixXd> ym(y.values.data(), 3 * Eigen::Index{y.n}, y.vertices);
  const MatrixXd c = ym * ym.transpose();
  const Eigen::SelfAdjointEigenSolver<MatrixXd> reference(c);
  const Eigen::Index rows = c.rows();
  const double top = reference.eigenvalues()[rows - 1];
  ASSERT_GT(a.count, 0u);
  for (uint32_t k = 0; k < a.count; ++k) {
    EXPECT_NEAR(a.energy[k], reference.eigenvalues()[rows - 1 - k], 1e-10 * top) << k;
  }
  const Eigen::Map<const MatrixXd> v(a.vectors.data(), rows, a.stored);
  EXPECT_LT((v.transpose() * v - MatrixXd::Identity(a.stored, a.stored)).cwiseAbs().maxCoeff(), 1e-9);
  for (uint32_t k = 0; k < a.stored; ++k) {
    EXPECT_LT((c * v.col(k) - a.energy[k] * v.col(k)).norm(), 1e-9 * top) << k;
    const double gap_before = k > 0 ? a.energy[k - 1] - a.energy[k] : INFINITY;
    const double gap_after = k + 1 < a.count ? a.energy[k] - a.energy[k + 1] : INFINITY;
    if (std::min(gap_before, gap_after) > 1e-2 * top) {
      EXPECT_GT(std::abs(v.col(k).dot(reference.eigenvectors().col(rows - 1 - k))), 1.0 - 1e-9) << k;
    }
  }
}

// Every vector of an analysis that keeps its reduction (step 0).
WindowAnalysis with_all_vectors(const Trajectories& y) {
  WindowAnalysis all = analyse_window(y, 0.0, 2);
  EXPECT_EQ(all.stored, 0u);
  EXPECT_TRUE(find_vectors(all, all.count));
  return all;
}

// Few vectors kept (found by inverse iteration, or Eigen's solver for more
// than a quarter) and all of them (found from the kept reduction), with a
// multiple singular value and a close cluster among them.
TEST(KltAnalysis, KeptVectorsAreOrthonormalEigenvectorsFewOrAll) {
  const std::vector<double> singular = {90, 60, 60, 41, 40.9999, 40.9998, 20, 7, 3, 1};
  for (uint32_t n : {20u, 33u}) {
    // Without noise 60 is an exact double eigenvalue, and the cluster at 41
    // is three eigenvalues less than 1e-4 of the largest apart.
    for (double noise : {1e-3, 0.0}) {
      const Trajectories y = low_rank(n, 300, singular, noise, n);
      const WindowAnalysis all = with_all_vectors(y);
      EXPECT_EQ(all.stored, all.count);
      expect_eigenpairs(y, all);
      for (uint32_t wanted : {1u, 3u, 6u, 9u, 3 * n / 2}) {
        if (wanted > all.count) continue;
        for (unsigned threads : {1u, 2u}) {
          const WindowAnalysis few = analyse_window(y, step_keeping(all, wanted), threads);
          EXPECT_EQ(few.stored, wanted) << n;
          expect_eigenpairs(y, few);
        }
      }
    }
  }
}

// Vectors found from the reduction a few at a time equal those found at
// once, bit for bit (a search's trials find more as their steps get finer);
// an analysis without its reduction finds none.
TEST(KltAnalysis, VectorsFoundInStepsEqualThoseFoundAtOnce) {
  const std::vector<double> singular = {90, 60, 60, 41, 40.9999, 40.9998, 20, 7, 3, 1};
  const Trajectories y = low_rank(20, 300, singular, 1e-3, 7);
  const WindowAnalysis all = with_all_vectors(y);
  WindowAnalysis steps = analyse_window(y, 0.0, 1);
  for (uint32_t count : {2u, 2u, 5u, 6u, 30u, all.count}) {
    ASSERT_TRUE(find_vectors(steps, count));
    ASSERT_EQ(steps.stored, count);
    ASSERT_EQ(steps.vectors.size(), size_t{count} * 60);
    EXPECT_TRUE(std::equal(steps.vectors.begin(), steps.vectors.end(), all.vectors.begin())) << count;
  }
  EXPECT_FALSE(find_vectors(steps, all.count + 1));
  WindowAnalysis few = analyse_window(y, step_keeping(all, 3), 2);
  EXPECT_TRUE(find_vectors(few, 2));
  EXPECT_EQ(few.stored, 3u);
  EXPECT_FALSE(find_vectors(few, 4));
  EXPECT_EQ(few.stored, 3u);
}

// A rank-deficient window: every frame the same (rank 3 at most), and one
// with no motion at all (no components).
TEST(KltAnalysis, DegenerateWindows) {
  Trajectories constant;
  constant.resize(40, 50);
  for (uint32_t v = 0; v < 50; ++v) {
    for (uint32_t a = 0; a < 3; ++a) {
      for (uint32_t t = 0; t < 40; ++t) constant.values[v * 120 + a * 40 + t] = 0.1 * v + a - 0.3 * v * a;
    }
  }
  const WindowAnalysis a = analyse_window(constant, 1e-3, 2);
  EXPECT_LE(a.stored, 3u);
  EXPECT_GE(a.stored, 1u);
  expect_eigenpairs(constant, a);

  // One vertex: the first of the two halves the covariance is summed from
  // has no columns (and 90 rows: large enough for Eigen's blocked products,
  // which divide by the inner size).
  Trajectories one;
  one.resize(30, 1);
  for (uint32_t i = 0; i < 90; ++i) one.values[i] = std::sin(0.7 * i) + 0.1 * i;
  expect_eigenpairs(one, with_all_vectors(one));
  expect_eigenpairs(one, analyse_window(one, 1e-3, 2));

  // A step so coarse that no component is a candidate: energies, no vectors.
  const WindowAnalysis coarse = analyse_window(constant, 1e30, 2);
  EXPECT_GE(coarse.count, 1u);
  EXPECT_EQ(coarse.stored, 0u);
  EXPECT_TRUE(coarse.vectors.empty());

  Trajectories still;
  still.resize(10, 20);
  std::fill(still.values.begin(), still.values.end(), 0.0);
  WindowAnalysis none = analyse_window(still, 0.0, 2);
  EXPECT_EQ(none.count, 0u);
  EXPECT_EQ(none.stored, 0u);
  EXPECT_TRUE(none.vectors.empty());
  EXPECT_TRUE(find_vectors(none, 0));
  EXPECT_FALSE(find_vectors(none, 1));
}

}  // namespace
}  // namespace meshseq::codec
