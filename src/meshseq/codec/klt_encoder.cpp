#include "meshseq/codec/klt_encoder.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>

#include "meshseq/codec/klt_products.h"
#include "meshseq/codec/quantization.h"
#include "meshseq/codec/spatial_quantizer.h"
#include "meshseq/core/parallel.h"

namespace meshseq::codec {

bool klt_products_avx2() {
#if MESHSEQ_KLT_AVX2 && !defined(MESHSEQ_NO_CLONES)
  static const bool supported = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return supported;
#else
  return false;
#endif
}

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Coefficients = Eigen::Ref<const MatrixXd>;
using Eigen::VectorXd;

// Components with coefficients of rms below this many steps are not tried.
constexpr double kPrefilter = 0.2;
// Windows keeping the vectors of at most 1 / kPartialFraction of their
// components find only those (analyse_window()).
constexpr Index kPartialFraction = 4;
// The columns of find_vectors()' products.
constexpr Index kReductionColumns = 32;
// Bits a component costs besides its streams (its share of the side
// information).
constexpr double kComponentSideBits = 16.0;
// 2^(e / 8) = 1 / kMaxBasisValue.
constexpr int32_t kMinBasisStepExponent = -8 * 28;
static_assert(kMaxBasisValue == int32_t{1} << 28);

Eigen::Map<const MatrixXd> matrix(const Trajectories& y) {
  return {y.values.data(), 3 * Index{y.n}, Index{y.vertices}};
}

// f(h, first, count) for the two halves h = 0, 1 of `cols` columns (the
// first of cols / 2), on two threads where `threads` allows: products split
// so take the same values on any number of threads (each half is one Eigen
// product, of the same shape). A half without columns (one vertex) is not
// called: Eigen's products divide by their inner size.
template <typename F>
void in_two_halves(Index cols, unsigned threads, F f) {
  const Index half = cols / 2;
  std::vector<std::function<bool()>> tasks;
  if (half > 0) {
    tasks.emplace_back([&] {
      f(0, Index{0}, half);
      return true;
    });
  }
  if (cols - half > 0) {
    tasks.emplace_back([&] {
      f(1, half, cols - half);
      return true;
    });
  }
  run_all(tasks, {}, threads);
}

// Solves (T - sigma I) x = y in place for a symmetric tridiagonal T
// (diagonal d, off-diagonal e, e[i] = T(i + 1, i)): Gaussian elimination
// with partial pivoting, a pivot smaller than `tiny` taken as `tiny` (T -
// sigma I is singular when sigma is an eigenvalue: inverse iteration wants
// exactly that solve).
class ShiftedTridiagonal {
 public:
  ShiftedTridiagonal(const VectorXd& d, const VectorXd& e, double sigma, double tiny) {
    const Index n = d.size();
    u0_.resize(n), u1_.resize(n), u2_.resize(n), l_.resize(n), swapped_.assign(static_cast<size_t>(n), 0);
    auto pivot = [tiny](double p) { return std::abs(p) >= tiny ? p : (p < 0 ? -tiny : tiny); };
    // Row k of the elimination, in columns k, k + 1, k + 2.
    double r0 = d[0] - sigma, r1 = n > 1 ? e[0] : 0.0, r2 = 0.0;
    for (Index k = 0; k + 1 < n; ++k) {
      const double c = e[k], a = d[k + 1] - sigma, b = k + 2 < n ? e[k + 1] : 0.0;
      if (std::abs(r0) >= std::abs(c)) {
        r0 = pivot(r0);
        l_[k] = c / r0;
        u0_[k] = r0, u1_[k] = r1, u2_[k] = r2;
        r0 = a - l_[k] * r1, r1 = b - l_[k] * r2, r2 = 0.0;
      } else {
        swapped_[static_cast<size_t>(k)] = 1;
        l_[k] = r0 / c;
        u0_[k] = c, u1_[k] = a, u2_[k] = b;
        r0 = r1 - l_[k] * a, r1 = r2 - l_[k] * b, r2 = 0.0;
      }
    }
    u0_[n - 1] = pivot(r0);
  }

  void solve(VectorXd& x) const {
    const Index n = x.size();
    for (Index k = 0; k + 1 < n; ++k) {
      if (swapped_[static_cast<size_t>(k)]) std::swap(x[k], x[k + 1]);
      x[k + 1] -= l_[k] * x[k];
    }
    for (Index k = n - 1; k >= 0; --k) {
      double v = x[k];
      if (k + 1 < n) v -= u1_[k] * x[k + 1];
      if (k + 2 < n) v -= u2_[k] * x[k + 2];
      x[k] = v / u0_[k];
    }
  }

 private:
  VectorXd u0_, u1_, u2_, l_;
  std::vector<uint8_t> swapped_;
};

// The eigenvectors of the symmetric tridiagonal T (d, e as above) for its
// eigenvalues (decreasing), by inverse iteration, as LAPACK's dstein: three
// solves with T - lambda I from a pseudo-random start, each followed by
// Gram-Schmidt against the vectors already found in the same cluster
// (eigenvalues less than 1e-3 ||T|| apart), so that a cluster or a multiple
// eigenvalue gets an orthonormal set. Found in order, a few at a time
// (extend()): vector k is the same whether it was found with the ones before
// it in one call or in several. Deterministic.
class InverseIteration {
 public:
  InverseIteration(VectorXd d, VectorXd e) : d_(std::move(d)), e_(std::move(e)) {
    const Index n = d_.size();
    for (Index i = 0; i < n; ++i) {
      norm_ =
          std::max(norm_, std::abs(d_[i]) + (i > 0 ? std::abs(e_[i - 1]) : 0.0) + (i + 1 < n ? std::abs(e_[i]) : 0.0));
    }
    tiny_ = std::max(norm_, 1e-300) * std::numeric_limits<double>::epsilon();
    z_.resize(n, 0);
  }

  Index found() const { return z_.cols(); }
  // The vectors found, n x found(), in the order of the eigenvalues.
  const MatrixXd& vectors() const { return z_; }

  // Finds the vectors of lambda[found(), lambda.size()) (lambda: the
  // eigenvalues so far, decreasing, the first found() as before; none when
  // lambda holds no more).
  void extend(std::span<const double> lambda) {
    const Index n = d_.size();
    Index k = z_.cols();
    if (static_cast<Index>(lambda.size()) <= k) return;
    z_.conservativeResize(n, static_cast<Index>(lambda.size()));
    VectorXd x(n);
    auto orthogonalize = [&] {  // against the cluster's vectors found so far
      for (Index j = cluster_; j < k; ++j) x -= z_.col(j).dot(x) * z_.col(j);
    };
    for (; k < z_.cols(); ++k) {
      const double sigma = lambda[static_cast<size_t>(k)];
      if (k > 0 && lambda[static_cast<size_t>(k) - 1] - sigma > 1e-3 * norm_) cluster_ = k;
      const ShiftedTridiagonal t(d_, e_, sigma, tiny_);
      for (int attempt = 0;; ++attempt) {
        for (Index i = 0; i < n; ++i) x[i] = next_random();
        double length = 0.0;
        for (int iteration = 0; iteration < 3; ++iteration) {
          t.solve(x);
          orthogonalize();
          length = x.norm();
          if (!(length > 0.0) || !std::isfinite(length)) break;
          x /= length;
        }
        // A start in the span of the cluster's vectors leaves nothing: start
        // again elsewhere (a unit vector at last, which cannot fail for all).
        if (length > 0.0 && std::isfinite(length)) break;
        if (attempt >= 3) {
          x.setZero();
          x[(k + attempt) % n] = 1.0;
          orthogonalize();
          if (x.norm() > 0.0) x /= x.norm();
          break;
        }
      }
      z_.col(k) = x;
    }
  }

 private:
  double next_random() {  // in [-1, 1), the same sequence everywhere
    seed_ = seed_ * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(seed_ >> 11) * 0x1p-52 - 1.0;
  }

  VectorXd d_, e_;
  double norm_ = 0.0;  // the largest absolute row sum of T
  double tiny_ = 0.0;
  MatrixXd z_;
  Index cluster_ = 0;  // the first vector of the current cluster
  uint64_t seed_ = 0x9E3779B97F4A7C15ull;
};

// A symmetric C reduced to a tridiagonal T = Q^T C Q, Q kept as Householder
// reflectors in Eigen's packed form.
struct Tridiagonal {
  MatrixXd packed;
  VectorXd h, diagonal, sub;
  // Q, as Eigen's Tridiagonalization::matrixQ() has it.
  Eigen::HouseholderSequence<MatrixXd, VectorXd> q() const {
    return Eigen::HouseholderSequence<MatrixXd, VectorXd>(packed, h).setLength(packed.rows() - 1).setShift(1);
  }
};

// C (its lower triangle) reduced; Eigen's Tridiagonalization, AVX2 + FMA
// where the CPU has them.
Tridiagonal tridiagonalize(MatrixXd c) {
  Tridiagonal t;
  const Index n = c.rows();
#if MESHSEQ_KLT_AVX2
  if (klt_products_avx2() && n >= 2) {
    t.h.resize(n - 1), t.diagonal.resize(n), t.sub.resize(n - 1);
    tridiagonalize_avx2(c.data(), n, t.h.data(), t.diagonal.data(), t.sub.data());
    t.packed = std::move(c);
    return t;
  }
#endif
  const Eigen::Tridiagonalization<MatrixXd> tri(c);
  c.resize(0, 0);
  t.packed = tri.packedMatrix();
  t.h = tri.householderCoefficients();
  t.diagonal = tri.diagonal();
  t.sub = tri.subDiagonal();
  return t;
}

}  // namespace

// A window's covariance reduced, kept so that its vectors are found as the
// trials need them (find_vectors()).
struct WindowReduction {
  WindowReduction(Tridiagonal t, std::vector<double> eigenvalues)
      : tri(std::move(t)), iteration(tri.diagonal, tri.sub), lambda(std::move(eigenvalues)) {}
  Tridiagonal tri;
  InverseIteration iteration;
  std::vector<double> lambda;  // T's positive eigenvalues, decreasing (C's / its scale)
};

namespace {

struct Quantized {
  QuantizedBasis basis;  // the candidates' quantized vectors
  MatrixXd b;            // their dequantized values (as the decoder's floats), 3n x K
};

Quantized quantize_basis(const WindowAnalysis& a, uint32_t count, double q) {
  Quantized out;
  const uint32_t rows = 3 * a.n;
  out.basis.rows = rows;
  out.basis.components = count;
  out.basis.values.resize(size_t{count} * rows);
  out.b.resize(rows, count);
  for (uint32_t k = 0; k < count; ++k) {
    const double s = std::sqrt(a.energy[k]);
    // The step q / s_k, but no finer than 2^-28 (entries of a unit vector
    // then stay within kMaxBasisValue; finer is below float precision).
    const int32_t e = static_cast<int32_t>(
        std::clamp(std::round(8.0 * std::log2(q / s)), double{kMinBasisStepExponent}, double{kMaxBasisExponent}));
    const float step = basis_step(e);
    out.basis.exponents.push_back(e);
    int32_t* v = out.basis.values.data() + size_t{k} * rows;
    for (uint32_t r = 0; r < rows; ++r) {
      const double x = std::nearbyint(a.vectors[size_t{k} * rows + r] / step);
      v[r] = static_cast<int32_t>(std::clamp(x, double{-kMaxBasisValue}, double{kMaxBasisValue}));
      out.b(r, k) = static_cast<double>(static_cast<float>(v[r]) * step);
    }
    out.basis.orders.push_back(best_basis_order(std::span<const int32_t>(v, rows), a.n));
  }
  return out;
}

// The decoder's time for a window, in bits: a coefficient frame costs this
// many bits' worth per vertex besides its bits, a basis entry this many
// (measured on cow and samba, one thread each: about 67 ns per vertex and
// frame, 10 ns per bit and 47 ns per basis entry).
constexpr double kVertexCost = 7.0;
constexpr double kBasisEntryCost = 5.0;

// The frames of the first coefficient stream, of m = ceil(K / 3): the split
// that lets two threads decode the window soonest, by the model above
// (`bits`: each component's bits coded alone). The decoder takes the two
// streams first and the basis on whichever thread is done first. Any split
// decodes; this one only moves work between the threads (the first frame
// of the second stream starts without a previous frame and with fresh
// contexts, wherever it is: about 0.1 % of the bits).
uint32_t balanced_split(std::span<const double> bits, uint32_t vertices, double basis_entries) {
  const uint32_t m_count = static_cast<uint32_t>((bits.size() + 2) / 3);
  std::vector<double> cost(m_count, kVertexCost * vertices);
  for (size_t k = 0; k < bits.size(); ++k) cost[k / 3] += bits[k];
  const double total = std::accumulate(cost.begin(), cost.end(), 0.0), basis = kBasisEntryCost * basis_entries;
  uint32_t best = m_count;
  double best_time = INFINITY, first = 0.0;
  for (uint32_t s = 1; s <= m_count; ++s) {
    first += cost[s - 1];
    const double second = total - first;
    const double time = std::max({first, second, std::min(first, second) + basis});
    if (time < best_time) best_time = time, best = s;
  }
  return best;
}

// The coefficient fields of `c` (K x V) as ceil(K / 3) spatial frames coded
// in two streams, the first of `first_stream` frames; `values` receives the
// decoded values.
struct CodedFields {
  std::vector<int32_t> values;
  std::vector<uint8_t> first, second;
  uint32_t first_stream = 0;
};

CodedFields code_fields(const Coefficients& c, float q, uint32_t first_stream, const CodingGraph& graph,
                        unsigned threads) {
  const uint32_t k_count = static_cast<uint32_t>(c.rows()), vertices = static_cast<uint32_t>(c.cols());
  const uint32_t m_count = (k_count + 2) / 3;
  const size_t stride = 3 * size_t{vertices};
  std::vector<float> input(m_count * stride, 0.0f);
  for (uint32_t k = 0; k < k_count; ++k) {
    float* f = input.data() + (k / 3) * stride + k % 3;
    for (uint32_t v = 0; v < vertices; ++v) f[3 * size_t{v}] = static_cast<float>(c(k, v));
  }
  CodedFields out;
  out.values.assign(m_count * stride, 0);
  std::vector<Predictors> predictors(m_count);
  out.first_stream = first_stream;
  const std::vector<SpatialFrame> a =
      coefficient_spatial_frames(out.values, predictors, 0, out.first_stream, vertices, input.data(), q);
  const std::vector<SpatialFrame> b =
      coefficient_spatial_frames(out.values, predictors, out.first_stream, m_count, vertices, input.data(), q);
  // The two streams hold their own frames (values, predictors, references):
  // coded on two threads, the same bytes as one after the other.
  std::vector<std::function<bool()>> tasks;
  if (!a.empty()) {
    tasks.emplace_back([&] {
      spatial_quantize(a, graph, true);
      out.first = encode_spatial(a, graph, true);
      return true;
    });
  }
  if (!b.empty()) {
    tasks.emplace_back([&] {
      spatial_quantize(b, graph, false);
      out.second = encode_spatial(b, graph, false);
      return true;
    });
  }
  run_all(tasks, {}, threads);
  return out;
}

// out = G^-1 R, the least-squares coefficients from the normal equations
// (G = B^T B, K x K; R = B^T Y, K x cols; both column-major): G's inverse
// times R, a product (AVX2 + FMA where the CPU has them) on two halves of
// the columns. B's columns are quantized unit vectors, nearly orthonormal,
// so G is close to the identity and its inverse as accurate as two
// triangular solves per column, which took 3-4 times as long.
void least_squares(const MatrixXd& g, const double* r, Index cols, double* out, unsigned threads) {
  const Index k = g.rows();
  MatrixXd inverse = g.ldlt().solve(MatrixXd::Identity(k, k));
  inverse = (0.5 * (inverse + inverse.transpose())).eval();  // exactly symmetric: G^-T R = G^-1 R
  [[maybe_unused]] const bool avx2 = klt_products_avx2();
  in_two_halves(cols, threads, [&](int, Index first, Index count) {
#if MESHSEQ_KLT_AVX2
    if (avx2) return transposed_product_avx2(inverse.data(), k, k, r + first * k, count, out + first * k, k);
#endif
    Eigen::Map<MatrixXd>(out + first * k, k, count).noalias() =
        inverse * Eigen::Map<const MatrixXd>(r + first * k, k, count);
  });
}

// Bits of one component's coefficients coded alone (one frame, x only),
// from `row` (its V coefficients), which becomes their dequantized values.
double code_alone(float* row, uint32_t vertices, float q, const CodingGraph& graph) {
  std::vector<int32_t> frame(3 * size_t{vertices});  // position layout
  const Predictor predictor =
      spatial_quantize_first_axis(std::span<const float>(row, vertices), q, graph, frame.data());
  const double bits = 8.0 * static_cast<double>(encode_first_axis(frame.data(), predictor, graph).size());
  for (uint32_t v = 0; v < vertices; ++v) row[v] = dequantize(frame[3 * size_t{graph.position[v]}], q, kFractionBits);
  return bits;
}

// f(c(k, v), rows[k V + v]) for every entry of the K x V column-major
// coefficients and K rows of V floats each, by tiles of 16 vertices (between
// the two layouts: a row of `c` read or written on its own misses the cache
// at every vertex). The coefficients are coded as floats and dequantize to
// floats, so nothing is lost.
template <typename F>
void by_tiles(Eigen::Map<MatrixXd>& c, float* rows, F f) {
  constexpr Index kTile = 16;
  const Index k_count = c.rows(), vertices = c.cols();
  for (Index first = 0; first < vertices; first += kTile) {
    const Index last = std::min(vertices, first + kTile);
    for (Index k = 0; k < k_count; ++k) {
      for (Index v = first; v < last; ++v) f(c(k, v), rows[k * vertices + v]);
    }
  }
}

// The components worth their bits among the candidates (indices into them),
// and in `kept_bits` the bits of their coefficients coded alone. `c` (the
// candidates' least-squares coefficients) becomes their dequantized values,
// each row coded alone; `bty` is B^T Y and `btb` B^T B; `rows` has room for
// c's values as floats.
std::vector<uint32_t> choose_components(const Quantized& qb, const Coefficients& bty, const MatrixXd& btb,
                                        Eigen::Map<MatrixXd>& c, float q, const CodingGraph& graph, unsigned threads,
                                        float* rows, std::vector<double>* kept_bits) {
  const Index k_count = c.rows();
  const uint32_t vertices = static_cast<uint32_t>(c.cols());
  by_tiles(c, rows, [](double x, float& row) { row = static_cast<float>(x); });
  std::vector<double> bits(static_cast<size_t>(k_count)), coefficient_bits(static_cast<size_t>(k_count));
  // Each candidate coded alone, independently: interleaved over the
  // threads (task i takes i, i + stride, ..., so that the costlier
  // leading components spread), each writing its own row and count.
  std::vector<std::function<bool()>> tasks;
  const Index stride = std::max<Index>(1, std::min<Index>(k_count, threads == 0 ? 2 : threads));
  for (Index first = 0; first < stride; ++first) {
    tasks.emplace_back([&, first] {
      for (Index k = first; k < k_count; k += stride) {
        bits[static_cast<size_t>(k)] = coefficient_bits[static_cast<size_t>(k)] =
            code_alone(rows + k * Index{vertices}, vertices, q, graph);
        QuantizedBasis one;
        one.rows = qb.basis.rows;
        one.components = 1;
        one.exponents = {0};
        one.orders = {qb.basis.orders[static_cast<size_t>(k)]};
        one.values.assign(qb.basis.values.begin() + k * qb.basis.rows,
                          qb.basis.values.begin() + (k + 1) * qb.basis.rows);
        bits[static_cast<size_t>(k)] += 8.0 * static_cast<double>(encode_basis(one).size()) + kComponentSideBits;
      }
      return true;
    });
  }
  run_all(tasks, {}, threads);
  by_tiles(c, rows, [](double& x, float row) { x = row; });
  // The squared error that dropping component k adds to the reconstruction
  // with every candidate, R = Y - B Cq: 2 b_k^T R cq_k + |b_k|^2 |cq_k|^2,
  // where b_k^T R cq_k = (B^T Y)_k . cq_k - (B^T B G)_kk with G = Cq Cq^T:
  // products of K x V and K x K matrices, none of 3n x V.
  const Eigen::Map<MatrixXd>& cq = c;
  std::array<MatrixXd, 2> g_halves = {MatrixXd::Zero(k_count, k_count), MatrixXd::Zero(k_count, k_count)};
  in_two_halves(cq.cols(), threads, [&](int h, Index first, Index count) {
    g_halves[h].noalias() = cq.middleCols(first, count) * cq.middleCols(first, count).transpose();
  });
  const MatrixXd g = g_halves[0] + g_halves[1];
  const double lambda = static_cast<double>(q) * q * std::log(2.0) / 6.0;
  std::vector<uint32_t> kept;
  for (Index k = 0; k < k_count; ++k) {
    const double residual = bty.row(k).dot(cq.row(k)) - btb.row(k).dot(g.col(k));
    const double added = 2.0 * residual + btb(k, k) * g(k, k);
    if (added > lambda * bits[static_cast<size_t>(k)]) {
      kept.push_back(static_cast<uint32_t>(k));
      kept_bits->push_back(coefficient_bits[static_cast<size_t>(k)]);
    }
  }
  return kept;
}

}  // namespace

void Trajectories::resize(uint32_t frames, uint32_t vertex_count) {
  n = frames;
  vertices = vertex_count;
  values.resize(size_t{3} * n * vertices);
}

void Trajectories::set_frames(uint32_t first, uint32_t count, std::span<const float> xyz) {
  const size_t stride = 3 * size_t{vertices}, rows = 3 * size_t{n};
  for (uint32_t v = 0; v < vertices; ++v) {
    for (uint32_t a = 0; a < 3; ++a) {
      double* y = values.data() + v * rows + size_t{a} * n + first;
      const float* f = xyz.data() + 3 * size_t{v} + a;
      for (uint32_t t = 0; t < count; ++t) y[t] = f[t * stride];
    }
  }
}

void Trajectories::get_frames(uint32_t first, uint32_t count, std::span<float> xyz) const {
  const size_t stride = 3 * size_t{vertices}, rows = 3 * size_t{n};
  for (uint32_t v = 0; v < vertices; ++v) {
    for (uint32_t a = 0; a < 3; ++a) {
      const double* y = values.data() + v * rows + size_t{a} * n + first;
      float* f = xyz.data() + 3 * size_t{v} + a;
      for (uint32_t t = 0; t < count; ++t) f[t * stride] = static_cast<float>(y[t]);
    }
  }
}

void KltScratch::reserve(uint32_t candidates, uint32_t vertices) {
  const size_t size = size_t{candidates} * vertices;
  if (coefficients.size() >= size) return;
  // Freed before the larger ones are allocated.
  coefficients = {};
  products = {};
  rows = {};
  coefficients.resize(size);
  products.resize(size);
  rows.resize(size);
}

uint32_t candidate_count(const WindowAnalysis& a, double step) {
  uint32_t count = 0;
  while (count < a.count && std::sqrt(a.energy[count] / a.vertices) >= kPrefilter * step) ++count;
  return count;
}

WindowAnalysis analyse_window(const Trajectories& y, double keep_step, unsigned threads) {
  const Eigen::Map<const MatrixXd> ym = matrix(y);
  const Index rows = ym.rows();
  // Y Y^T as the sum of its two halves' (the vertices split in two).
  std::array<MatrixXd, 2> halves = {MatrixXd::Zero(rows, rows), MatrixXd::Zero(rows, rows)};
  [[maybe_unused]] const bool avx2 = klt_products_avx2();
  in_two_halves(ym.cols(), threads, [&](int half, Index first, Index count) {
#if MESHSEQ_KLT_AVX2
    if (avx2) return rank_update_lower_avx2(ym.data() + first * rows, rows, count, halves[half].data());
#endif
    halves[half].selfadjointView<Eigen::Lower>().rankUpdate(ym.middleCols(first, count));
  });
  MatrixXd cov = std::move(halves[0]);
  cov.triangularView<Eigen::Lower>() += halves[1];
  halves[1] = MatrixXd();
  WindowAnalysis a;
  a.n = y.n;
  a.vertices = y.vertices;
  // With the vectors of most components kept (one window keeps them all),
  // Eigen's solver, which finds every vector. With few kept (a few dozen of
  // hundreds, as each of several windows keeps), only theirs: C scaled to
  // entries of at most 1 (as Eigen's solver does) and reduced to a
  // tridiagonal T = Q^T C Q, every eigenvalue of T, the vectors kept by
  // inverse iteration on T, then Q z; a fraction of the full solver's time
  // (chicken's 600 x 600 windows keep 36 and 96: 5 and 9 ms, where all the
  // vectors cost about 90 ms more than the eigenvalues alone).
  const double scale = cov.triangularView<Eigen::Lower>().toDenseMatrix().cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return a;  // no motion at all: no components
  cov.triangularView<Eigen::Lower>() /= scale;
  Tridiagonal tri = tridiagonalize(std::move(cov));
  const VectorXd &diagonal = tri.diagonal, &off = tri.sub;
  Eigen::SelfAdjointEigenSolver<MatrixXd> values;
  values.computeFromTridiagonal(diagonal, off, Eigen::EigenvaluesOnly);
  // Eigen sorts increasingly; the components with some energy, decreasingly.
  std::vector<double> lambda;
  for (Index i = rows - 1; i >= 0; --i) {
    const double e = values.eigenvalues()[i];
    if (!(e > 0.0)) break;
    lambda.push_back(e);
    a.energy.push_back(e * scale);
  }
  a.count = static_cast<uint32_t>(a.energy.size());
  if (keep_step == 0.0) {
    // The reduction kept, no vectors yet: find_vectors() finds them.
    if (a.count > 0) a.reduction = std::make_shared<WindowReduction>(std::move(tri), std::move(lambda));
    return a;
  }
  a.stored = candidate_count(a, keep_step);
  lambda.resize(a.stored);
  if (a.stored == 0) return a;  // (Eigen's Householder product is not defined on no columns)
  MatrixXd v;
  if (a.stored <= rows / kPartialFraction) {
    InverseIteration iteration(diagonal, off);
    iteration.extend(lambda);
    v = tri.q() * iteration.vectors();
  } else {
    Eigen::SelfAdjointEigenSolver<MatrixXd> all;
    all.computeFromTridiagonal(diagonal, off, Eigen::ComputeEigenvectors);
    v = tri.q() * all.eigenvectors().rowwise().reverse().leftCols(a.stored);
  }
  a.vectors.assign(v.data(), v.data() + v.size());
  return a;
}

bool find_vectors(WindowAnalysis& a, uint32_t count) {
  if (count <= a.stored) return true;
  if (!a.reduction || count > a.count) return false;
  WindowReduction& r = *a.reduction;
  r.iteration.extend(std::span<const double>(r.lambda).first(count));
  // Q z in blocks of kReductionColumns columns from the first, the last one
  // padded with zeros: every product has the same shape, so that vector k
  // takes the same roundings however many calls found it (Eigen's blocking
  // depends on the shape). A partial last block is done again.
  const Index rows = 3 * Index{a.n}, first = a.stored / kReductionColumns * kReductionColumns;
  a.vectors.resize(static_cast<size_t>(first * rows));
  MatrixXd block(rows, kReductionColumns);
  for (Index b = first; b < Index{count}; b += kReductionColumns) {
    const Index cols = std::min<Index>(kReductionColumns, count - b);
    block.setZero();
    block.leftCols(cols) = r.iteration.vectors().middleCols(b, cols);
    const MatrixXd v = r.tri.q() * block;
    a.vectors.insert(a.vectors.end(), v.data(), v.data() + cols * rows);
  }
  a.stored = count;
  assert(a.vectors.size() == size_t{count} * 3 * a.n);
  return true;
}

CodedWindow code_window(const WindowAnalysis& a, const Trajectories& y, uint32_t index, uint32_t first_frame,
                        float step, const CodingGraph& graph, KltScratch& scratch, unsigned threads) {
  const double q = step;
  const uint32_t vertices = a.vertices;
  const uint32_t candidates = candidate_count(a, q);
  assert(candidates <= a.stored);
  WindowChunk chunk;
  chunk.index = index;
  chunk.first_frame = first_frame;
  chunk.frames = a.n;
  chunk.step = step;
  CodedWindow out;
  std::vector<uint8_t> basis_bytes;
  CodedFields fields;
  if (candidates > 0) {
    const Eigen::Map<const MatrixXd> ym = matrix(y);
    Quantized qb = quantize_basis(a, candidates, q);
    scratch.reserve(candidates, vertices);
    // B^T Y (the one product with the window's 3n x V values), B^T B, and
    // the candidates' least-squares coefficients, which choose_components()
    // turns into their dequantized values.
    Eigen::Map<MatrixXd> bty_map(scratch.products.data(), candidates, vertices);
    [[maybe_unused]] const bool avx2 = klt_products_avx2();
    in_two_halves(ym.cols(), threads, [&](int, Index first, Index count) {
#if MESHSEQ_KLT_AVX2
      if (avx2) {
        return transposed_product_avx2(qb.b.data(), qb.b.rows(), candidates, ym.data() + first * ym.rows(), count,
                                       bty_map.data() + first * candidates, candidates);
      }
#endif
      bty_map.middleCols(first, count).noalias() = qb.b.transpose() * ym.middleCols(first, count);
    });
    const MatrixXd btb = qb.b.transpose() * qb.b;
    Eigen::Map<MatrixXd> c(scratch.coefficients.data(), candidates, vertices);
    least_squares(btb, bty_map.data(), vertices, c.data(), threads);
    std::vector<double> kept_bits;
    const std::vector<uint32_t> kept =
        choose_components(qb, bty_map, btb, c, step, graph, threads, scratch.rows.data(), &kept_bits);
    const Index k_count = static_cast<Index>(kept.size());
    QuantizedBasis basis;
    basis.rows = qb.basis.rows;
    basis.components = static_cast<uint32_t>(kept.size());
    if (!kept.empty()) {
      // The kept components' basis, and the coefficients fitted to it from
      // the kept rows of B^T Y and B^T B.
      MatrixXd kept_btb(k_count, k_count);
      for (size_t i = 0; i < kept.size(); ++i) {
        const uint32_t k = kept[i];
        basis.exponents.push_back(qb.basis.exponents[k]);
        basis.orders.push_back(qb.basis.orders[k]);
        basis.values.insert(basis.values.end(), qb.basis.values.begin() + size_t{k} * basis.rows,
                            qb.basis.values.begin() + size_t{k + 1} * basis.rows);
        for (size_t j = 0; j < kept.size(); ++j)
          kept_btb(static_cast<Index>(i), static_cast<Index>(j)) = btb(k, kept[j]);
      }
      qb = Quantized{};
      // The kept rows of B^T Y, packed in place (row i of column v moves
      // back from kept[i] >= i, each read before its place is written).
      double* kept_bty = scratch.products.data();
      for (Index v = 0; v < Index{vertices}; ++v) {
        for (Index i = 0; i < k_count; ++i) {
          kept_bty[v * k_count + i] = kept_bty[v * Index{candidates} + kept[static_cast<size_t>(i)]];
        }
      }
      Eigen::Map<MatrixXd> kty(scratch.coefficients.data(), k_count, vertices);
      least_squares(kept_btb, kept_bty, vertices, kty.data(), threads);
      basis_bytes = encode_basis(basis);
      const uint32_t first_stream =
          balanced_split(kept_bits, vertices, static_cast<double>(basis.rows) * basis.components);
      fields = code_fields(kty, step, first_stream, graph, threads);
      out.basis = basis.dequantized();
      out.coefficients.resize(size_t{basis.components} * vertices);
      dequantize_coefficients(fields.values, 0, (basis.components + 2) / 3, basis.components, vertices, step,
                              out.coefficients.data(), vertices);
      fields.values = {};
    }
    chunk.components = basis.components;
  }
  chunk.first_stream = fields.first_stream;
  chunk.basis = basis_bytes;
  chunk.first = fields.first;
  chunk.second = fields.second;
  out.chunk = framed_chunk(ChunkType::kGof, serialize_window_chunk(chunk));
  out.components = chunk.components;
  out.basis_bytes = basis_bytes.size();
  out.coefficient_bytes = fields.first.size() + fields.second.size();
  return out;
}

void reconstruct_frames(const CodedWindow& coded, uint32_t n, uint32_t vertices, uint32_t first, uint32_t count,
                        float* out, unsigned threads) {
  synthesize_frames(coded.basis.data(), coded.coefficients.data(), vertices, n, coded.components, vertices, first,
                    first + count, out, threads);
}

}  // namespace meshseq::codec
