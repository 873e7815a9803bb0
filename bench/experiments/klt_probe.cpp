// Research probe for issue 17 (not part of the codec): how many bits a
// temporal KLT per window of frames (trajectory PCA, basis sent) takes on top
// of the default profile's spatial DPCM, predictors and contexts, against the
// lifting. Every figure is real: the range coder's output sizes (basis, mean
// shape, coefficient streams) plus the side information a chunk would need,
// and the KG error of the decoded reconstruction (streams decoded again and
// checked against the encoder's values).
//
// Per window of n frames (X: n x 3V):
//   1. optionally the mean shape mu (3V), coded as one LF frame of the
//      spatial coder, predicted from the previous window's mean;
//   2. the temporal basis from the Gram matrix of the (centred) trajectories:
//      shared (3V samples of length n: n x n), per axis (three n x n), or
//      joint (V samples of length 3n, xyz together: 3n x 3n);
//   3. components kept by RD cost, each basis vector quantized with the step
//      the Lagrangian gives (q / s_k, times alpha) and coded by DPCM along
//      time with adaptive contexts;
//   4. the coefficients (least squares against the quantized basis) coded
//      by the spatial coder: a component is a "frame" (shared, per axis:
//      x y z of one component; joint: three components as x y z);
//   5. the reconstruction mu' + B' C' and its KG error.
// docs/DECISIONS.md ("Temporal transform: lifting or trajectory KLT
// (research)") has the measurements and the commands.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <vector>

#include "klt_quantizer.h"
#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/spatial_coder.h"
#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/entropy/integer_coder.h"
#include "meshseq/entropy/range_coder.h"
#include "meshseq/io/formats.h"
#include "meshseq/metrics/metrics.h"

namespace meshseq::experiments {
namespace {

using codec::CodingGraph;
using codec::Predictors;
using codec::SpatialFrame;
using Eigen::MatrixXd;
using Eigen::VectorXd;

enum class BasisMode { kShared, kPerAxis, kJoint };

struct Params {
  uint32_t window = 0;  // 0: the whole sequence
  BasisMode basis = BasisMode::kShared;
  bool center = true;          // subtract and code the window's mean shape
  bool mean_temporal = true;   // predict the mean from the previous window's
  int lf_frames = -1;          // leading coefficient frames coded as LF (-1: all)
  bool one_stream = true;      // all frames of a group in one stream (contexts across components)
  double alpha = 1.0;          // basis step = alpha q / s_k
  double mean_beta = 1.0;      // mean step = mean_beta q / sqrt(n)
  double k_lambda = 1.0;       // factor on lambda for dropping components
  double prefilter = 0.2;      // components with rms < prefilter q are not tried
  int basis_order = -1;        // DPCM order of the basis (-1: chosen per component)
  QuantizerOptions quant;      // dead zone / RDOQ of the coefficients
  double step_exponent = 0.0;  // q_k = q (rms_k / rms_0)^step_exponent
  uint32_t max_k = 0;          // at most this many components per window (0: no cap)
  bool verbose = false;
  bool measuring = false;  // costing components alone (no decoding check)
};

// Side information per window a chunk would carry: framing and CRC (8
// bytes), n and K (4), the step (4), one byte per component for its basis
// step and one for its coefficient step, the predictor order of the basis.
double side_bits(uint32_t components) { return 8.0 * (16 + 2.0 * components) + 2.0 * components; }

// Steps are sent as 1/8 octave exponents: what both sides use.
double grid_step(double s) { return std::exp2(std::round(8.0 * std::log2(s)) / 8.0); }

struct Sequence3 {
  uint32_t frames = 0, vertices = 0;
  std::vector<float> pos;  // frames x 3V
  Connectivity conn;
  double diagonal = 0;
};

Sequence3 load(const std::string& obj, const std::string& pc2) {
  io::SourceOptions so;
  so.mesh_path = obj;
  auto src = io::open_source(pc2, so);
  if (!src.ok()) throw std::runtime_error(std::string(src.status().message()));
  auto seq = read_all(**src);
  if (!seq.ok()) throw std::runtime_error(std::string(seq.status().message()));
  Sequence3 s;
  s.frames = seq->info.frame_count;
  s.vertices = seq->info.vertex_count;
  s.pos = std::move(seq->positions);
  s.conn = seq->connectivity;
  double lo[3], hi[3];
  for (int c = 0; c < 3; ++c) lo[c] = hi[c] = s.pos[static_cast<size_t>(c)];
  for (size_t i = 0; i < 3 * size_t{s.vertices}; ++i) {
    lo[i % 3] = std::min<double>(lo[i % 3], s.pos[i]);
    hi[i % 3] = std::max<double>(hi[i % 3], s.pos[i]);
  }
  s.diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                         (hi[2] - lo[2]) * (hi[2] - lo[2]));
  return s;
}

// ---------------------------------------------------------------------------
// Basis coding: each column of B (segments of `seg` entries, one per axis in
// joint mode) quantized with its step and coded as DPCM residuals of order 0,
// 1 or 2 along time (the order chosen per column), adaptive Exp-Golomb with
// contexts on the previous residual's magnitude.

constexpr int kBasisContexts = 5;
int basis_context(int64_t prev) {
  const int64_t m = std::llabs(prev);
  return m == 0 ? 0 : m == 1 ? 1 : m < 4 ? 2 : m < 16 ? 3 : 4;
}

int64_t basis_prediction(const std::vector<int64_t>& v, size_t t, size_t seg_start, int order) {
  const size_t i = t - seg_start;
  if (order == 0 || i == 0) return 0;
  if (order == 1 || i == 1) return v[t - 1];
  return 2 * v[t - 1] - v[t - 2];
}

struct BasisCode {
  double bits = 0;
  MatrixXd dequantized;  // rows x K
};

BasisCode code_basis(const MatrixXd& b, const std::vector<double>& steps, size_t seg, int forced_order) {
  entropy::RangeEncoder enc;
  std::array<entropy::SIntModel, kBasisContexts> models{};
  entropy::TreeModel<2> order_model;
  BasisCode out;
  out.dequantized.resize(b.rows(), b.cols());
  std::vector<std::vector<int64_t>> ints(static_cast<size_t>(b.cols()));
  std::vector<int> orders(static_cast<size_t>(b.cols()));
  for (Eigen::Index k = 0; k < b.cols(); ++k) {
    auto& v = ints[static_cast<size_t>(k)];
    v.resize(static_cast<size_t>(b.rows()));
    for (Eigen::Index t = 0; t < b.rows(); ++t) v[static_cast<size_t>(t)] = std::llround(b(t, k) / steps[k]);
    int best = 0;
    int64_t best_cost = INT64_MAX;
    for (int order = 0; order < 3; ++order) {
      if (forced_order >= 0 && order != forced_order) continue;
      int64_t cost = 0;
      for (size_t t = 0; t < v.size(); ++t) cost += std::llabs(v[t] - basis_prediction(v, t, t - t % seg, order));
      if (cost < best_cost) best_cost = cost, best = order;
    }
    orders[static_cast<size_t>(k)] = best;
    order_model.encode(enc, static_cast<uint32_t>(best));
    int64_t prev = 0;
    for (size_t t = 0; t < v.size(); ++t) {
      const int64_t r = v[t] - basis_prediction(v, t, t - t % seg, best);
      models[static_cast<size_t>(basis_context(prev))].encode(enc, static_cast<int32_t>(r));
      prev = r;
    }
  }
  const std::vector<uint8_t> bytes = enc.finish();
  out.bits = 8.0 * static_cast<double>(bytes.size());
  // Decode again (what a decoder does) and dequantize.
  entropy::RangeDecoder dec(bytes);
  std::array<entropy::SIntModel, kBasisContexts> dmodels{};
  entropy::TreeModel<2> dorder;
  for (Eigen::Index k = 0; k < b.cols(); ++k) {
    const int order = static_cast<int>(dorder.decode(dec));
    std::vector<int64_t> v(static_cast<size_t>(b.rows()));
    int64_t prev = 0;
    for (size_t t = 0; t < v.size(); ++t) {
      int32_t r = 0;
      if (!dmodels[static_cast<size_t>(basis_context(prev))].decode(dec, &r)) throw std::runtime_error("basis decode");
      v[t] = r + basis_prediction(v, t, t - t % seg, order);
      prev = r;
    }
    if (order != orders[static_cast<size_t>(k)] || v != ints[static_cast<size_t>(k)]) {
      throw std::runtime_error("basis decode mismatch");
    }
    for (Eigen::Index t = 0; t < b.rows(); ++t)
      out.dequantized(t, k) = static_cast<double>(v[static_cast<size_t>(t)]) * steps[k];
  }
  return out;
}

// ---------------------------------------------------------------------------
// Spatial coding of coefficient frames (vertex layout, 3 values per vertex).

struct FieldSet {
  std::vector<std::vector<float>> input;         // per frame, 3V
  std::vector<std::array<float, 3>> steps;       // per frame
  std::vector<std::vector<double>> dequantized;  // per frame, 3V (after coding)
  std::vector<double> stream_bits;               // per stream
  std::vector<double> frame_bits;                // per frame (only with one stream per frame)
};

// Codes frames [first, last) as one stream (or one per frame), lf or hf.
void code_group(FieldSet& fs, size_t first, size_t last, bool lf, bool one_stream, const CodingGraph& g,
                const std::vector<int32_t>* first_ref, const QuantizerOptions& qo, bool check = true) {
  if (first >= last) return;
  const size_t n3 = fs.input[first].size();
  auto run = [&](size_t a, size_t b) {
    std::vector<std::vector<int32_t>> values(b - a, std::vector<int32_t>(n3));
    std::vector<Predictors> preds(b - a);
    std::vector<SpatialFrame> frames(b - a);
    for (size_t k = a; k < b; ++k) {
      SpatialFrame& f = frames[k - a];
      f.values = values[k - a].data();
      f.predictors = &preds[k - a];
      f.input = fs.input[k].data();
      f.step = fs.steps[k];
      f.ref = (k == first && first_ref) ? first_ref->data() : nullptr;
    }
    quantize_frames(frames, g, lf, qo);
    const std::vector<uint8_t> bytes = codec::encode_spatial(frames, g, lf);
    const double bits = 8.0 * static_cast<double>(bytes.size());
    fs.stream_bits.push_back(bits);
    if (b - a == 1) fs.frame_bits[a] = bits;
    // The decoder's side.
    std::vector<std::vector<int32_t>> dvalues(b - a, std::vector<int32_t>(n3));
    std::vector<Predictors> dpreds(b - a);
    std::vector<SpatialFrame> dframes(b - a);
    for (size_t k = a; k < b; ++k) {
      dframes[k - a].values = dvalues[k - a].data();
      dframes[k - a].predictors = &dpreds[k - a];
      dframes[k - a].ref = frames[k - a].ref;
    }
    // (Not for the streams that only cost components for the choice of K:
    // what a decoder runs is then the final streams alone.)
    if (!check) {
      dvalues = values;
    } else if (!codec::decode_spatial(bytes, dframes, g, lf) || dvalues != values) {
      throw std::runtime_error("spatial decode mismatch");
    }
    for (size_t k = a; k < b; ++k) {
      auto& out = fs.dequantized[k];
      out.resize(n3);
      for (size_t i = 0; i < n3; ++i) {
        out[i] = static_cast<double>(dvalues[k - a][i]) * fs.steps[k][i % 3] / codec::kFractionOne;
      }
    }
  };
  if (one_stream) {
    run(first, last);
  } else {
    for (size_t k = first; k < last; ++k) run(k, k + 1);
  }
}

// ---------------------------------------------------------------------------
// Window transform (computed once per window, independent of the step).

struct WindowBasis {
  uint32_t first = 0, n = 0;
  VectorXd mean;  // 3V
  MatrixXd u;     // basis columns, rows = n (shared) or 3n (joint); per axis: three blocks
  std::vector<MatrixXd> u_axis;
  VectorXd energy;  // eigenvalues (descending), shared/joint
  std::vector<VectorXd> energy_axis;
};

MatrixXd window_matrix(const Sequence3& s, uint32_t first, uint32_t n) {
  const Eigen::Index cols = 3 * static_cast<Eigen::Index>(s.vertices);
  MatrixXd x(n, cols);
  for (uint32_t t = 0; t < n; ++t) {
    const float* f = s.pos.data() + size_t{first + t} * static_cast<size_t>(cols);
    for (Eigen::Index i = 0; i < cols; ++i) x(t, i) = f[i];
  }
  return x;
}

// Joint layout: Y (3n x V), Y(a n + t, v) = X(t, 3v + a).
MatrixXd joint_of(const MatrixXd& x) {
  const Eigen::Index n = x.rows(), v = x.cols() / 3;
  MatrixXd y(3 * n, v);
  for (Eigen::Index j = 0; j < v; ++j) {
    for (int a = 0; a < 3; ++a) y.block(a * n, j, n, 1) = x.col(3 * j + a);
  }
  return y;
}

void eigen_descending(const MatrixXd& gram, MatrixXd* u, VectorXd* e) {
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(gram);
  *e = eig.eigenvalues().reverse().cwiseMax(0.0);
  *u = eig.eigenvectors().rowwise().reverse();
}

WindowBasis analyse_window(const Sequence3& s, uint32_t first, uint32_t n, const Params& p) {
  WindowBasis w;
  w.first = first, w.n = n;
  MatrixXd x = window_matrix(s, first, n);
  w.mean = x.colwise().mean().transpose();
  if (p.center) x.rowwise() -= w.mean.transpose();
  switch (p.basis) {
    case BasisMode::kShared:
      eigen_descending(x * x.transpose(), &w.u, &w.energy);
      break;
    case BasisMode::kPerAxis:
      for (int a = 0; a < 3; ++a) {
        MatrixXd xa(n, s.vertices);
        for (uint32_t j = 0; j < s.vertices; ++j) xa.col(j) = x.col(3 * j + a);
        MatrixXd u;
        VectorXd e;
        eigen_descending(xa * xa.transpose(), &u, &e);
        w.u_axis.push_back(u), w.energy_axis.push_back(e);
      }
      break;
    case BasisMode::kJoint: {
      const MatrixXd y = joint_of(x);
      eigen_descending(y * y.transpose(), &w.u, &w.energy);
      break;
    }
  }
  return w;
}

// ---------------------------------------------------------------------------
// Coding one window at step q.

struct WindowResult {
  double basis_bits = 0, coef_bits = 0, mean_bits = 0, side = 0;
  uint32_t components = 0;
  std::vector<double> comp_bits;  // per component, coefficients coded alone (measure mode)
  std::vector<double> basis_k;    // per component, basis coded alone (measure mode)
  std::vector<double> delta_d;    // per component, squared error added by dropping it (measure mode)
};

struct CodingState {
  std::vector<double> prev_mean;  // decoded mean of the previous window (3V), or empty
};

// The coefficient fields of `kept` components as spatial frames.
struct Layout {
  std::vector<std::vector<float>> input;
  std::vector<std::array<float, 3>> steps;
};

// Coefficients c (K x samples) of the kept components against the quantized
// basis bq, as frames: shared (samples 3V), joint (samples V, 3 per frame).
Layout fields_of(const MatrixXd& c, BasisMode mode, uint32_t vertices, const std::vector<double>& qk) {
  Layout l;
  const Eigen::Index k_count = c.rows();
  if (mode == BasisMode::kJoint) {
    for (Eigen::Index m = 0; m < (k_count + 2) / 3; ++m) {
      std::vector<float> f(3 * size_t{vertices}, 0.0f);
      std::array<float, 3> st{1, 1, 1};
      for (int a = 0; a < 3; ++a) {
        const Eigen::Index k = 3 * m + a;
        if (k >= k_count) continue;
        st[static_cast<size_t>(a)] = static_cast<float>(qk[static_cast<size_t>(k)]);
        for (uint32_t v = 0; v < vertices; ++v) f[3 * size_t{v} + static_cast<size_t>(a)] = static_cast<float>(c(k, v));
      }
      l.input.push_back(std::move(f));
      l.steps.push_back(st);
    }
  } else {
    for (Eigen::Index k = 0; k < k_count; ++k) {
      std::vector<float> f(3 * size_t{vertices});
      for (size_t i = 0; i < f.size(); ++i) f[i] = static_cast<float>(c(k, static_cast<Eigen::Index>(i)));
      l.input.push_back(std::move(f));
      const float q = static_cast<float>(qk[static_cast<size_t>(k)]);
      l.steps.push_back({q, q, q});
    }
  }
  return l;
}

// Codes the coefficient frames; returns the dequantized frames.
FieldSet code_fields(Layout l, const Params& p, const CodingGraph& g, double* bits) {
  FieldSet fs;
  fs.input = std::move(l.input);
  fs.steps = std::move(l.steps);
  fs.dequantized.resize(fs.input.size());
  fs.frame_bits.assign(fs.input.size(), 0.0);
  const size_t lf =
      p.lf_frames < 0 ? fs.input.size() : std::min<size_t>(fs.input.size(), static_cast<size_t>(p.lf_frames));
  code_group(fs, 0, lf, true, p.one_stream, g, nullptr, p.quant, !p.measuring);
  code_group(fs, lf, fs.input.size(), false, p.one_stream, g, nullptr, p.quant, !p.measuring);
  *bits = std::accumulate(fs.stream_bits.begin(), fs.stream_bits.end(), 0.0);
  return fs;
}

// The basis columns and energies of a window as one list of components
// (per-axis mode: component k has three columns, one per axis, and is coded
// as one frame).
struct Candidates {
  MatrixXd u;  // rows x K (shared, joint)
  std::vector<MatrixXd> u_axis;
  std::vector<double> rms;  // per component: rms of its coefficients
  size_t seg = 0;
};

Candidates candidates(const WindowBasis& w, const Params& p, uint32_t vertices, double q) {
  Candidates c;
  auto keep = [&](const VectorXd& e, double samples) {
    Eigen::Index k = 0;
    while (k < e.size() && std::sqrt(e[k] / samples) >= p.prefilter * q) ++k;
    return k;
  };
  if (p.basis == BasisMode::kPerAxis) {
    Eigen::Index k = 0;
    for (int a = 0; a < 3; ++a) k = std::max(k, keep(w.energy_axis[static_cast<size_t>(a)], vertices));
    for (int a = 0; a < 3; ++a) c.u_axis.push_back(w.u_axis[static_cast<size_t>(a)].leftCols(k));
    for (Eigen::Index i = 0; i < k; ++i) {
      double e = 0;
      for (int a = 0; a < 3; ++a) e += w.energy_axis[static_cast<size_t>(a)][i];
      c.rms.push_back(std::sqrt(e / (3.0 * vertices)));
    }
    c.seg = w.n;
    return c;
  }
  const double samples = p.basis == BasisMode::kJoint ? vertices : 3.0 * vertices;
  const Eigen::Index k = keep(w.energy, samples);
  c.u = w.u.leftCols(k);
  for (Eigen::Index i = 0; i < k; ++i) c.rms.push_back(std::sqrt(w.energy[i] / samples));
  c.seg = w.n;
  return c;
}

struct Trial {
  WindowResult r;
  MatrixXd recon;  // n x 3V, centred part only
};

// One component per frame (x only) in joint mode, for measuring each alone.
Layout fields_alone(const MatrixXd& c, uint32_t vertices, const std::vector<double>& qk) {
  Layout l;
  for (Eigen::Index k = 0; k < c.rows(); ++k) {
    std::vector<float> f(3 * size_t{vertices}, 0.0f);
    for (uint32_t v = 0; v < vertices; ++v) f[3 * size_t{v}] = static_cast<float>(c(k, v));
    l.input.push_back(std::move(f));
    l.steps.push_back({static_cast<float>(qk[static_cast<size_t>(k)]), 1, 1});
  }
  return l;
}

// The quantized basis and coefficients of one "plane" (shared: the n x 3V
// trajectories; joint: the 3n x V ones; per axis: the n x V of one axis).
struct Plane {
  MatrixXd b;   // dequantized basis, rows x K
  MatrixXd c;   // coefficients, K x samples (unquantized)
  MatrixXd cq;  // dequantized coefficients
  MatrixXd x;   // the centred data of the plane
};

// Squared error added by dropping each component: 2 b' R c' + |b|^2 |c|^2
// with R the residual of the reconstruction with every component.
void add_drop_costs(const Plane& pl, std::vector<double>* d) {
  const MatrixXd r = pl.x - pl.b * pl.cq;
  d->resize(static_cast<size_t>(pl.b.cols()), 0.0);
  for (Eigen::Index k = 0; k < pl.b.cols(); ++k) {
    const VectorXd rc = r * pl.cq.row(k).transpose();
    (*d)[static_cast<size_t>(k)] += 2.0 * pl.b.col(k).dot(rc) + pl.b.col(k).squaredNorm() * pl.cq.row(k).squaredNorm();
  }
}

// Codes the components `kept` of the candidates at step q (basis, then the
// coefficients against the quantized basis). With `measure`, each component
// is also costed alone (its basis and coefficients in streams of their own)
// with the error its removal would add, for the RD choice of components.
Trial code_components(const Candidates& cand, const std::vector<size_t>& kept, const MatrixXd& xc, const Params& p,
                      const CodingGraph& g, double q, uint32_t vertices, bool measure) {
  Trial tr;
  const Eigen::Index n = xc.rows();
  const Eigen::Index kk = static_cast<Eigen::Index>(kept.size());
  Params pp = p;
  if (measure) pp.one_stream = false, pp.measuring = true;
  std::vector<double> qk;
  for (size_t k : kept) qk.push_back(grid_step(q * std::pow(cand.rms[k] / cand.rms[0], p.step_exponent)));
  tr.recon = MatrixXd::Zero(n, xc.cols());
  tr.r.components = static_cast<uint32_t>(kept.size());
  tr.r.side = side_bits(static_cast<uint32_t>(kept.size()));
  if (kept.empty()) return tr;
  const bool joint = p.basis == BasisMode::kJoint, per_axis = p.basis == BasisMode::kPerAxis;
  const double samples = joint ? vertices : per_axis ? vertices : 3.0 * vertices;
  std::vector<double> bsteps;
  for (size_t i = 0; i < kept.size(); ++i) {
    bsteps.push_back(grid_step(p.alpha * qk[i] / (cand.rms[kept[i]] * std::sqrt(samples))));
  }
  // The planes: their data and quantized bases.
  std::vector<Plane> planes(per_axis ? 3 : 1);
  for (size_t a = 0; a < planes.size(); ++a) {
    Plane& pl = planes[a];
    const MatrixXd& u = per_axis ? cand.u_axis[a] : cand.u;
    MatrixXd b(u.rows(), kk);
    for (Eigen::Index i = 0; i < kk; ++i) b.col(i) = u.col(static_cast<Eigen::Index>(kept[static_cast<size_t>(i)]));
    BasisCode bc = code_basis(b, bsteps, cand.seg, p.basis_order);
    tr.r.basis_bits += bc.bits;
    if (measure) {
      tr.r.basis_k.resize(kept.size(), 0.0);
      for (Eigen::Index i = 0; i < kk; ++i) {
        tr.r.basis_k[static_cast<size_t>(i)] +=
            code_basis(b.col(i), {bsteps[static_cast<size_t>(i)]}, cand.seg, p.basis_order).bits;
      }
    }
    pl.b = std::move(bc.dequantized);
    if (per_axis) {
      pl.x.resize(n, vertices);
      for (uint32_t j = 0; j < vertices; ++j) pl.x.col(j) = xc.col(3 * j + static_cast<Eigen::Index>(a));
    } else {
      pl.x = joint ? joint_of(xc) : xc;
    }
    pl.c = pl.b.colPivHouseholderQr().solve(pl.x);
  }
  // The coefficient fields: K x 3V (shared, per axis) or K x V (joint).
  MatrixXd c3(kk, joint ? Eigen::Index{vertices} : 3 * Eigen::Index{vertices});
  if (per_axis) {
    for (int a = 0; a < 3; ++a) {
      for (uint32_t j = 0; j < vertices; ++j) c3.col(3 * j + a) = planes[static_cast<size_t>(a)].c.col(j);
    }
  } else {
    c3 = planes[0].c;
  }
  const bool alone = measure && joint;
  const FieldSet fs = code_fields(alone ? fields_alone(c3, vertices, qk)
                                        : fields_of(c3, joint ? BasisMode::kJoint : BasisMode::kShared, vertices, qk),
                                  pp, g, &tr.r.coef_bits);
  if (measure) tr.r.comp_bits = fs.frame_bits;
  // Dequantized coefficients back into the planes, and the reconstruction.
  for (size_t a = 0; a < planes.size(); ++a) {
    Plane& pl = planes[a];
    pl.cq.resize(kk, pl.c.cols());
    for (Eigen::Index k = 0; k < kk; ++k) {
      for (Eigen::Index i = 0; i < pl.c.cols(); ++i) {
        double v;
        if (alone) {
          v = fs.dequantized[static_cast<size_t>(k)][3 * static_cast<size_t>(i)];
        } else if (joint) {
          v = fs.dequantized[static_cast<size_t>(k / 3)][3 * static_cast<size_t>(i) + static_cast<size_t>(k % 3)];
        } else if (per_axis) {
          v = fs.dequantized[static_cast<size_t>(k)][3 * static_cast<size_t>(i) + a];
        } else {
          v = fs.dequantized[static_cast<size_t>(k)][static_cast<size_t>(i)];
        }
        pl.cq(k, i) = v;
      }
    }
    const MatrixXd r = pl.b * pl.cq;
    if (per_axis) {
      for (uint32_t j = 0; j < vertices; ++j) tr.recon.col(3 * j + static_cast<Eigen::Index>(a)) = r.col(j);
    } else if (joint) {
      for (uint32_t j = 0; j < vertices; ++j) {
        for (int ax = 0; ax < 3; ++ax) tr.recon.col(3 * j + ax) = r.block(ax * n, j, n, 1);
      }
    } else {
      tr.recon = r;
    }
    if (measure) add_drop_costs(pl, &tr.r.delta_d);
  }
  return tr;
}

// Codes a window at step q: its mean shape (optional), then the components
// that pay for themselves. Returns the bits and writes the reconstruction.
WindowResult code_window(const Sequence3& s, const WindowBasis& w, const Params& p, const CodingGraph& g, double q,
                         CodingState& st, MatrixXd* recon) {
  WindowResult res;
  MatrixXd x = window_matrix(s, w.first, w.n);
  VectorXd mean_q = VectorXd::Zero(x.cols());
  if (p.center) {
    const double qm = grid_step(p.mean_beta * q / std::sqrt(static_cast<double>(w.n)));
    FieldSet fs;
    fs.input.emplace_back(w.mean.size());
    for (Eigen::Index i = 0; i < w.mean.size(); ++i)
      fs.input[0][static_cast<size_t>(i)] = static_cast<float>(w.mean[i]);
    fs.steps.push_back({static_cast<float>(qm), static_cast<float>(qm), static_cast<float>(qm)});
    fs.dequantized.resize(1);
    fs.frame_bits.assign(1, 0.0);
    std::vector<int32_t> ref;
    if (p.mean_temporal && !st.prev_mean.empty()) {
      ref.resize(st.prev_mean.size());
      for (size_t i = 0; i < ref.size(); ++i) {
        ref[i] = static_cast<int32_t>(std::llround(std::clamp(st.prev_mean[i] * codec::kFractionOne / qm, -1e9, 1e9)));
      }
    }
    code_group(fs, 0, 1, true, true, g, ref.empty() ? nullptr : &ref, p.quant);
    res.mean_bits = fs.stream_bits[0];
    for (Eigen::Index i = 0; i < mean_q.size(); ++i) mean_q[i] = fs.dequantized[0][static_cast<size_t>(i)];
    st.prev_mean = fs.dequantized[0];
    res.side += 8;  // the mean's step
    x.rowwise() -= mean_q.transpose();
  }
  const Candidates cand = candidates(w, p, s.vertices, q);
  std::vector<size_t> kept(cand.rms.size());
  std::iota(kept.begin(), kept.end(), size_t{0});
  if (p.k_lambda > 0 && !kept.empty()) {
    const Trial m = code_components(cand, kept, x, p, g, q, s.vertices, true);
    const double lambda = p.k_lambda * q * q * std::log(2.0) / 6.0;
    std::vector<size_t> chosen;
    for (size_t i = 0; i < kept.size(); ++i) {
      const double bits = m.r.comp_bits[i] + m.r.basis_k[i] + 16.0;
      if (m.r.delta_d[i] > lambda * bits) chosen.push_back(kept[i]);
    }
    kept = chosen;
  }
  if (p.max_k && kept.size() > p.max_k) kept.resize(p.max_k);
  const Trial t = code_components(cand, kept, x, p, g, q, s.vertices, false);
  res.basis_bits = t.r.basis_bits, res.coef_bits = t.r.coef_bits, res.components = t.r.components;
  res.side += t.r.side;
  *recon = t.recon;
  recon->rowwise() += mean_q.transpose();
  return res;
}

struct PointResult {
  double bits = 0, basis = 0, coef = 0, mean = 0, side = 0, kg = 0, mean_k = 0;
  uint32_t max_k = 0;
};

// `recon_out`: when not null, receives every reconstructed frame.
PointResult code_sequence(const Sequence3& s, const std::vector<WindowBasis>& windows, const Params& p,
                          const CodingGraph& g, double q, std::vector<float>* recon_out) {
  PointResult pr;
  if (recon_out) recon_out->assign(s.pos.size(), 0.0f);
  CodingState st;
  ErrorAccumulator acc(s.vertices);
  const size_t stride = 3 * size_t{s.vertices};
  std::vector<float> frame(stride);
  for (const WindowBasis& w : windows) {
    MatrixXd recon;
    const WindowResult r = code_window(s, w, p, g, q, st, &recon);
    pr.basis += r.basis_bits, pr.coef += r.coef_bits, pr.mean += r.mean_bits, pr.side += r.side;
    pr.mean_k += r.components * static_cast<double>(w.n);
    pr.max_k = std::max(pr.max_k, r.components);
    if (p.verbose) {
      std::fprintf(stderr, "  window %u+%u: K %u basis %.0f coef %.0f mean %.0f bits\n", w.first, w.n, r.components,
                   r.basis_bits, r.coef_bits, r.mean_bits);
    }
    for (uint32_t t = 0; t < w.n; ++t) {
      for (size_t i = 0; i < stride; ++i) frame[i] = static_cast<float>(recon(t, static_cast<Eigen::Index>(i)));
      acc.add_frame(std::span<const float>(s.pos.data() + (w.first + t) * stride, stride), frame);
      if (recon_out) std::copy(frame.begin(), frame.end(), recon_out->begin() + (w.first + t) * stride);
    }
  }
  pr.mean_k /= s.frames;
  pr.bits = pr.basis + pr.coef + pr.mean + pr.side;
  pr.kg = acc.result().kg_error_percent;
  return pr;
}

// ||G - E(G)||, E(G) the per-frame mean of each coordinate (the KG norm).
double spread(const Sequence3& s) {
  double sum = 0;
  const size_t stride = 3 * size_t{s.vertices};
  for (uint32_t t = 0; t < s.frames; ++t) {
    const float* f = s.pos.data() + t * stride;
    for (int a = 0; a < 3; ++a) {
      double m = 0;
      for (uint32_t v = 0; v < s.vertices; ++v) m += f[3 * size_t{v} + a];
      m /= s.vertices;
      for (uint32_t v = 0; v < s.vertices; ++v) sum += (f[3 * size_t{v} + a] - m) * (f[3 * size_t{v} + a] - m);
    }
  }
  return std::sqrt(sum);
}

void write_pc2(const std::string& path, const Sequence3& s, const std::vector<float>& frames) {
  SequenceInfo info;
  info.frame_count = s.frames, info.vertex_count = s.vertices;
  io::SinkOptions so;
  so.overwrite = true;
  auto sink = io::open_sink(path, info, nullptr, so);
  if (!sink.ok()) throw std::runtime_error(std::string(sink.status().message()));
  const size_t stride = 3 * size_t{s.vertices};
  for (uint32_t t = 0; t < s.frames; ++t) {
    if (!(*sink)->write_frame(std::span<const float>(frames.data() + t * stride, stride)).ok()) {
      throw std::runtime_error("write " + path);
    }
  }
  if (!(*sink)->finish().ok()) throw std::runtime_error("finish " + path);
}

int run(int argc, char** argv) {
  CLI::App app{"Temporal KLT per window on top of the default profile's spatial coder (issue 17 research)"};
  std::string obj, pc2, name = "-", basis = "shared", qlist = "7,8,9,10,11";
  Params p;
  app.add_option("--obj", obj)->required();
  app.add_option("--pc2", pc2)->required();
  app.add_option("--name", name, "label of the configuration in the output");
  app.add_option("--window", p.window, "frames per window (0: the whole sequence)");
  app.add_option("--basis", basis, "shared | axis | joint");
  app.add_option("--center", p.center, "code the window's mean shape apart (1) or not (0)");
  app.add_option("--mean-temporal", p.mean_temporal, "predict the mean from the previous window's");
  app.add_option("--lf", p.lf_frames, "leading coefficient frames coded in LF mode (-1: all)");
  app.add_option("--one-stream", p.one_stream, "one stream per LF/HF group (1) or per frame (0)");
  app.add_option("--alpha", p.alpha, "basis step factor");
  app.add_option("--mean-beta", p.mean_beta, "mean step factor");
  app.add_option("--k-lambda", p.k_lambda, "lambda factor of the component choice (0: keep all tried)");
  app.add_option("--prefilter", p.prefilter, "components with rms below this many steps are not tried");
  app.add_option("--basis-order", p.basis_order, "DPCM order of the basis (-1: per component)");
  app.add_option("--step-exponent", p.step_exponent, "q_k = q (rms_k / rms_0)^e");
  app.add_option("--dead-zone", p.quant.dead_zone, "dead zone of the DPCM (own quantizer)");
  app.add_flag(
      "--own-quantizer", [&](int64_t) { p.quant.codec = false; }, "the probe's DPCM pass");
  app.add_flag(
      "--rdoq", [&](int64_t) { p.quant.codec = false, p.quant.rdoq = true; }, "RD-optimised residuals");
  app.add_option("--mu", p.quant.mu, "RDOQ Lagrangian (step^2 per bit)");
  app.add_option("--q", qlist, "steps as -log2(step / diagonal), comma separated");
  std::string write_recon, write_residual, reference;
  app.add_option("--max-k", p.max_k, "at most this many components per window");
  app.add_option("--write-recon", write_recon, "write the reconstruction (PC2; one step only)");
  app.add_option("--write-residual", write_residual, "write input - reconstruction (PC2; one step only)");
  app.add_option("--ref", reference,
                 "the original of a compensated input (PC2): KG relative to its spread (the compensation is undone "
                 "exactly)");
  bool even = false;
  app.add_flag("--even", even, "windows of nearly equal length");
  app.add_flag("-v", p.verbose);
  CLI11_PARSE(app, argc, argv);
  p.basis = basis == "joint" ? BasisMode::kJoint : basis == "axis" ? BasisMode::kPerAxis : BasisMode::kShared;

  const Sequence3 s = load(obj, pc2);
  auto enc = connectivity::encode(s.conn);
  if (!enc.ok()) throw std::runtime_error("connectivity");
  auto dec = connectivity::decode(enc->bytes, s.vertices);
  if (!dec.ok()) throw std::runtime_error("connectivity decode");
  const CodingGraph g = codec::make_graph_in_order(dec->connectivity, dec->traversal_order);
  // File header and chunk index (as a .msq has), connectivity and permutation.
  const double file_bits = 8.0 * (64 + static_cast<double>(enc->bytes.size()));

  // KG of an input that is the original minus a displacement the decoder
  // adds back: the error is the same, the spread the original's.
  double kg_scale = 1.0;
  if (!reference.empty()) {
    const Sequence3 r = load(obj, reference);
    kg_scale = spread(s) / spread(r);
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<WindowBasis> windows;
  const uint32_t wlen = p.window == 0 ? s.frames : p.window;
  // Windows of at most wlen frames: the last one shorter, or (--even) all of
  // nearly equal length.
  const uint32_t count = (s.frames + wlen - 1) / wlen;
  for (uint32_t i = 0, f = 0; i < count; ++i) {
    const uint32_t len = even ? (s.frames - f) / (count - i) : std::min(wlen, s.frames - f);
    windows.push_back(analyse_window(s, f, len, p));
    f += len;
  }
  const double t_analysis = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const double vf = static_cast<double>(s.vertices) * s.frames;
  std::printf("name,window,Q,bpvf,kg,basis,coef,mean,side,file,mean_k,max_k,seconds\n");
  size_t pos = 0;
  while (pos < qlist.size()) {
    size_t end = qlist.find(',', pos);
    if (end == std::string::npos) end = qlist.size();
    const double qexp = std::stod(qlist.substr(pos, end - pos));
    pos = end + 1;
    const auto t1 = std::chrono::steady_clock::now();
    std::vector<float> recon;
    PointResult r = code_sequence(s, windows, p, g, s.diagonal * std::exp2(-qexp),
                                  write_recon.empty() && write_residual.empty() ? nullptr : &recon);
    r.kg *= kg_scale;
    if (!write_recon.empty()) write_pc2(write_recon, s, recon);
    if (!write_residual.empty()) {
      for (size_t i = 0; i < recon.size(); ++i) recon[i] = s.pos[i] - recon[i];
      write_pc2(write_residual, s, recon);
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    std::printf("%s,%u,%.2f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.1f,%u,%.1f\n", name.c_str(), wlen, qexp,
                (r.bits + file_bits) / vf, r.kg, r.basis / vf, r.coef / vf, r.mean / vf, r.side / vf, file_bits / vf,
                r.mean_k, r.max_k, secs + t_analysis);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace meshseq::experiments

int main(int argc, char** argv) {
  try {
    return meshseq::experiments::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "klt_probe: %s\n", e.what());
    return 1;
  }
}
