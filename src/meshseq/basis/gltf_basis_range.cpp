#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <queue>
#include <tuple>

#include "meshseq/basis/basis_internal.h"
#include "meshseq/io/gltf_meshopt.h"

namespace meshseq::basis::internal {

namespace {

using io::GltfCompression;

// Keys kept at most this many frames apart (the interpolation error of a
// longer gap is rarely worth it, and the search stays linear).
constexpr uint32_t kMaxKeyGap = 32;
// Normal targets: their step in weight units makes a weight of its largest
// magnitude move a normal by at most 1 / kNormalSteps.
constexpr double kNormalSteps = 128.0;
// Float weights in one meshopt element (its 256 bytes).
constexpr size_t kWeightsPerElement = 64;
// The target steps tried around Delta / s_j with meshopt.
constexpr double kStepFactors[] = {0.5, 0.7071067811865476, 1.0, 1.4142135623730951, 2.0};

float dequantize(int16_t q, int n) { return std::fmax(static_cast<float>(q) / static_cast<float>(n), -1.0f); }

// One principal component as a quantized target, its weights per frame of
// the span, and what it costs and saves.
struct Candidate {
  io::MorphTarget target;
  std::vector<float> weights;  // per frame of the span
  double gain = 0.0;           // world-space squared length of the target per unit weight^2
  double error = 0.0;          // squared error of w_j d_j against c_j u_j over the span
  double bits = 0.0;           // the target, its weights and its JSON
  double weight_bits = 0.0;    // one weight
  double offset = 0.0;         // the coefficient at weight 0 (none: its smallest; else 0)
};

std::vector<uint8_t> padded(const std::vector<int16_t>& q, int bits) {
  const size_t per = bits == 8 ? 1 : 2;
  std::vector<uint8_t> out(q.size() / 3 * 4 * per, 0);
  for (size_t i = 0; i < q.size() / 3; ++i) {
    for (size_t c = 0; c < 3; ++c) std::memcpy(out.data() + (i * 4 + c) * per, &q[3 * i + c], per);
  }
  return out;
}

// Component j with target step du (in u units; ignored without quantization)
// and weights on a grid of about delta in position units (meshopt).
Candidate quantize_component(const RangeModel& m, size_t j, double delta, double du, double scale,
                             GltfCompression compression) {
  const size_t n = m.pca.rows, span = m.span;
  const double* u = m.pca.u_row(j);
  const double mu = m.max_u[j];
  Candidate c;
  c.weights.resize(span);
  std::vector<double> d(n);  // the target in world units per unit weight
  if (compression == GltfCompression::kNone) {
    // Weights in [0, 1], the shape keys' default range (Blender 3.4's
    // importer widens a key's range from its first weight only): w = (c -
    // min c) / (max c - min c), the target u (max c - min c), and min c u
    // moved into the base (build_range()).
    double lo = INFINITY, hi = -INFINITY;
    for (size_t t = 0; t < span; ++t) {
      lo = std::min(lo, m.pca.coefficient(j, t));
      hi = std::max(hi, m.pca.coefficient(j, t));
    }
    const double amplitude = hi > lo ? hi - lo : 1.0;
    c.offset = lo;
    c.target.bits = 32;
    c.target.values.resize(n);
    for (size_t i = 0; i < n; ++i) {
      c.target.values[i] = static_cast<float>(u[i] * amplitude);
      d[i] = c.target.values[i];
    }
    for (size_t t = 0; t < span; ++t) {
      c.weights[t] = static_cast<float>(std::clamp((m.pca.coefficient(j, t) - lo) / amplitude, 0.0, 1.0));
    }
  } else {
    // int8 when the step allows, within the type's range.
    const int range = mu <= 127.0 * du ? 127 : 32767;
    du = std::max(du, mu / range);
    if (!(du > 0.0)) du = 1.0;
    c.target.bits = range == 127 ? 8 : 16;
    c.target.quantized.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const double q = std::clamp(std::nearbyint(u[i] / du), -double(range), double(range));
      c.target.quantized[i] = static_cast<int16_t>(q);
      d[i] = scale * dequantize(c.target.quantized[i], range);
    }
    // w = c du range / S makes S w d = c u; with meshopt, w on a power-of-two
    // grid of about Delta in position units.
    const double to_weight = du * range / scale;
    const double step = std::exp2(std::clamp(std::floor(std::log2(delta * to_weight)), -100.0, 100.0));
    const bool grid = compression == GltfCompression::kMeshopt && std::isfinite(step);
    for (size_t t = 0; t < span; ++t) {
      const double w = m.pca.coefficient(j, t) * to_weight;
      c.weights[t] = static_cast<float>(grid ? std::nearbyint(w / step) * step : w);
    }
  }
  double dd = 0.0, dot = 0.0;
  for (size_t i = 0; i < n; ++i) {
    dd += d[i] * d[i];
    dot += d[i] * u[i];
  }
  c.gain = dd;
  for (size_t t = 0; t < span; ++t) {
    const double w = c.weights[t], coef = m.pca.coefficient(j, t) - c.offset;
    c.error += w * w * dd - 2.0 * w * coef * dot + coef * coef;
  }
  c.error = std::max(c.error, 0.0);
  const size_t v = n / 3;
  double target_bytes = 0.0, weight_bytes = 4.0 * span;
  if (compression == GltfCompression::kMeshopt) {
    const size_t stride = c.target.bits == 8 ? 4 : 8;
    target_bytes =
        double(io::internal::meshopt_encode_attributes(padded(c.target.quantized, c.target.bits), v, stride).size());
    const std::vector<uint32_t> words = io::internal::encode_exp_columns(c.weights, 1);
    weight_bytes = double(io::internal::meshopt_encode_attributes(
                              {reinterpret_cast<const uint8_t*>(words.data()), words.size() * 4}, span, 4)
                              .size());
  } else {
    target_bytes = double(v) * (c.target.bits == 8 ? 4 : c.target.bits == 16 ? 8 : 12);
  }
  c.bits = 8.0 * (target_bytes + weight_bytes + kTargetJsonBytes);
  c.weight_bits = 8.0 * weight_bytes / double(span);
  return c;
}

// Component j at the target step that minimises error + lambda bits: with
// meshopt around Delta / s_j (the high-rate optimum, which the codec's 0, 2,
// 4 or 8 bits per byte only approximate); with quantize int8 or int16 at
// full range (the rate is the type's); without quantization, float.
Candidate best_component(const RangeModel& m, size_t j, double delta, double lambda, double scale,
                         GltfCompression compression) {
  const double nominal = delta / m.pca.singular[j], mu = m.max_u[j];
  std::vector<double> steps;
  if (compression == GltfCompression::kMeshopt) {
    for (double f : kStepFactors) steps.push_back(nominal * f);
  } else if (compression == GltfCompression::kQuantize) {
    steps = {mu / 32767.0};
    if (mu <= 127.0 * nominal) steps.push_back(mu / 127.0);
  } else {
    steps = {nominal};
  }
  std::optional<Candidate> best;
  for (double du : steps) {
    Candidate c = quantize_component(m, j, delta, du, scale, compression);
    if (!best || c.error + lambda * c.bits < best->error + lambda * best->bits) best = std::move(c);
  }
  return std::move(*best);
}

// The quantized mean shape: int16 normalized in a node of scale S. The
// finest grid is S = the half extent; with meshopt a coarser one (S larger:
// the stored integers smaller) where it pays, about Delta / sqrt(frames) as
// the mean adds its error to every frame.
struct Base {
  double scale = 1.0;
  std::vector<int16_t> quantized;
  double error = 0.0;  // over the shown frames
  double bits = 0.0;
};

Base quantize_base(const RangeModel& m, double scale) {
  const size_t n = m.pca.rows;
  Base b;
  b.scale = scale;
  b.quantized.resize(n);
  double err = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double q = std::nearbyint((m.pca.mean[i] - m.translation[i % 3]) / scale * 32767.0);
    b.quantized[i] = static_cast<int16_t>(std::clamp(q, -32767.0, 32767.0));
    const double back = scale * dequantize(b.quantized[i], 32767) + m.translation[i % 3];
    err += (back - m.pca.mean[i]) * (back - m.pca.mean[i]);
  }
  b.error = err * m.shown;
  b.bits = 8.0 * double(io::internal::meshopt_encode_attributes(padded(b.quantized, 16), n / 3, 8).size());
  return b;
}

Base choose_base(const RangeModel& m, double delta, double lambda, GltfCompression compression) {
  if (compression == GltfCompression::kNone) {
    Base b;
    b.error = m.base_error;
    return b;
  }
  Base best = quantize_base(m, m.scale);
  if (compression != GltfCompression::kMeshopt) return best;
  const double nominal = delta / std::sqrt(double(m.shown)) * 32767.0;
  for (double f : kStepFactors) {
    const double scale = static_cast<float>(nominal * f);
    if (!(scale > m.scale) || !std::isfinite(scale)) continue;
    Base b = quantize_base(m, scale);
    if (b.error + lambda * b.bits < best.error + lambda * best.bits) best = std::move(b);
  }
  return best;
}

// The squared error of the frames strictly between keys a and b when they
// are interpolated linearly from the two.
double gap_error(const std::vector<Candidate>& c, size_t k, uint32_t a, uint32_t b) {
  double e = 0.0;
  for (uint32_t t = a + 1; t < b; ++t) {
    const float f = static_cast<float>(t - a) / static_cast<float>(b - a);
    for (size_t j = 0; j < k; ++j) {
      const float w0 = c[j].weights[a], w1 = c[j].weights[b];
      const double diff = double(c[j].weights[t]) - double(w0 + f * (w1 - w0));
      e += c[j].gain * diff * diff;
    }
  }
  return e;
}

// Drops keys greedily, cheapest first, while the error a removal adds is
// below `threshold` (lambda x a key's bits). Returns the keys kept (frame
// numbers within the span) and adds the error to *added.
std::vector<uint32_t> choose_keys(const std::vector<Candidate>& c, size_t k, uint32_t span, double threshold,
                                  double* added) {
  std::vector<uint32_t> prev(span), next(span), version(span, 0);
  std::vector<double> seg(span, 0.0);  // error of the gap from key i to next[i]
  for (uint32_t t = 0; t < span; ++t) {
    prev[t] = t == 0 ? 0 : t - 1;
    next[t] = t + 1;
  }
  using Entry = std::tuple<double, uint32_t, uint32_t>;  // cost, key, version
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  auto push = [&](uint32_t i) {
    if (i == 0 || i + 1 >= span || next[i] - prev[i] > kMaxKeyGap) return;
    const double cost = gap_error(c, k, prev[i], next[i]) - seg[prev[i]] - seg[i];
    queue.emplace(cost, i, ++version[i]);
  };
  for (uint32_t t = 1; t + 1 < span; ++t) push(t);
  std::vector<char> kept(span, 1);
  while (!queue.empty()) {
    const auto [cost, i, ver] = queue.top();
    queue.pop();
    if (ver != version[i] || !kept[i]) continue;
    if (cost > threshold) break;
    kept[i] = 0;
    *added += cost;
    const uint32_t a = prev[i], b = next[i];
    next[a] = b;
    prev[b] = a;
    seg[a] = gap_error(c, k, a, b);
    push(a);
    push(b);
  }
  std::vector<uint32_t> keys;
  for (uint32_t t = 0; t < span; ++t) {
    if (kept[t]) keys.push_back(t);
  }
  return keys;
}

// Normals as the viewer blends them: the mean shape's unit normals plus the
// least-squares fit over the span of the input's normals less those, by
// sum_j w_j(t) n_j with the weights as played (interpolated between keys).
void fit_normals(const RangeModel& m, const std::vector<uint32_t>& keys, io::MorphRange* r, bool meshopt) {
  const size_t n = m.pca.rows, span = m.span, k = r->targets.size();
  // The normals of the base as stored (the shape at weights 0).
  std::vector<float> shape(r->base);
  if (shape.empty()) {
    shape.resize(n);
    for (size_t i = 0; i < n; ++i) {
      shape[i] = static_cast<float>(r->scale * dequantize(r->base_quantized[i], 32767) + r->translation[i % 3]);
    }
  }
  r->base_normals.resize(n);
  vertex_normals(shape, *m.connectivity, r->base_normals);
  if (k == 0) return;
  Eigen::MatrixXd x(span, k);
  size_t at = 0;
  for (uint32_t t = 0; t < span; ++t) {
    while (at + 1 < keys.size() && keys[at + 1] <= t) ++at;
    const uint32_t a = keys[at], b = at + 1 < keys.size() ? keys[at + 1] : a;
    const float f = b > a ? static_cast<float>(t - a) / static_cast<float>(b - a) : 0.0f;
    for (size_t j = 0; j < k; ++j) {
      const float w0 = r->weights[at * k + j], w1 = b > a ? r->weights[(at + 1) * k + j] : w0;
      x(t, Eigen::Index(j)) = w0 + f * (w1 - w0);
    }
  }
  Eigen::MatrixXd residual = Eigen::Map<const Eigen::MatrixXf>(m.normals.data(), Eigen::Index(n), Eigen::Index(span))
                                 .transpose()
                                 .cast<double>();
  for (Eigen::Index i = 0; i < Eigen::Index(n); ++i) residual.col(i).array() -= r->base_normals[size_t(i)];
  Eigen::MatrixXd xtx = x.transpose() * x;
  xtx.diagonal().array() += 1e-9 * std::max(1.0, xtx.diagonal().maxCoeff());
  const Eigen::MatrixXd beta = xtx.ldlt().solve(x.transpose() * residual);
  for (size_t j = 0; j < k; ++j) {
    const double wmax = x.col(Eigen::Index(j)).cwiseAbs().maxCoeff();
    const double step = wmax > 0.0 ? std::exp2(std::floor(std::log2(1.0 / (kNormalSteps * wmax)))) : 1.0;
    auto& out = r->targets[j].normals;
    out.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const double v = beta(Eigen::Index(j), Eigen::Index(i));
      out[i] = static_cast<float>(meshopt ? std::nearbyint(v / step) * step : v);
    }
  }
}

}  // namespace

void vertex_normals(std::span<const float> xyz, const Connectivity& c, std::span<float> out) {
  std::fill(out.begin(), out.end(), 0.0f);
  std::vector<double> acc(out.size(), 0.0);
  for (const Triangle& t : c.triangles) {
    double p[3][3];
    for (int v = 0; v < 3; ++v) {
      for (int a = 0; a < 3; ++a) p[v][a] = xyz[3 * size_t(t[v]) + a];
    }
    const double e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2],
                 nz = e1[0] * e2[1] - e1[1] * e2[0];
    for (int v = 0; v < 3; ++v) {
      acc[3 * size_t(t[v])] += nx;
      acc[3 * size_t(t[v]) + 1] += ny;
      acc[3 * size_t(t[v]) + 2] += nz;
    }
  }
  for (size_t i = 0; i < out.size(); i += 3) {
    const double len = std::sqrt(acc[i] * acc[i] + acc[i + 1] * acc[i + 1] + acc[i + 2] * acc[i + 2]);
    if (len > 0.0) {
      for (int a = 0; a < 3; ++a) out[i + a] = static_cast<float>(acc[i + a] / len);
    }
  }
}

RangeModel model_range(const Sequence& s, uint32_t first, uint32_t shown, uint32_t span, uint32_t components,
                       const GltfBasisOptions& o) {
  const size_t n = s.info.floats_per_frame();
  RangeModel m;
  m.first = first;
  m.shown = shown;
  m.span = span;
  m.pca = truncated_basis({s.positions.data() + size_t{first} * n, size_t{span} * n}, n, span, components);
  double kept = 0.0;
  for (size_t j = 0; j < m.pca.components(); ++j) {
    kept += m.pca.singular[j] * m.pca.singular[j];
    double mu = 0.0, mc = 0.0;
    for (size_t i = 0; i < n; ++i) mu = std::max(mu, std::fabs(m.pca.u_row(j)[i]));
    for (uint32_t t = 0; t < span; ++t) mc = std::max(mc, std::fabs(m.pca.coefficient(j, t)));
    m.max_u.push_back(mu);
    m.max_c.push_back(mc);
  }
  m.tail_energy = std::max(0.0, m.pca.energy - kept);
  // The node: the mean shape's bounding box mapped onto [-1, 1] (one scale).
  double lo[3], hi[3];
  for (int c = 0; c < 3; ++c) {
    lo[c] = std::numeric_limits<double>::infinity();
    hi[c] = -lo[c];
  }
  for (size_t i = 0; i < n; ++i) {
    lo[i % 3] = std::min(lo[i % 3], m.pca.mean[i]);
    hi[i % 3] = std::max(hi[i % 3], m.pca.mean[i]);
  }
  double half = 0.0;
  for (int c = 0; c < 3; ++c) {
    half = std::max(half, (hi[c] - lo[c]) / 2);
    m.translation[c] = static_cast<float>((lo[c] + hi[c]) / 2);
  }
  m.base.resize(n);
  for (size_t i = 0; i < n; ++i) m.base[i] = static_cast<float>(m.pca.mean[i]);
  if (o.compression == GltfCompression::kNone) {
    m.translation = {0, 0, 0};
    double err = 0.0;
    for (size_t i = 0; i < n; ++i) err += (m.base[i] - m.pca.mean[i]) * (m.base[i] - m.pca.mean[i]);
    m.base_error = err * shown;
  } else {
    // Rounded up as a float so that the extreme vertices stay within +-1.
    m.scale = half > 0.0 ? std::nextafter(static_cast<float>(half), INFINITY) : 1.0;
  }
  m.connectivity = &s.connectivity;
  if (o.normals) {
    m.normals.resize(n * span);
    for (uint32_t t = 0; t < span; ++t) {
      vertex_normals(s.frame(first + t), s.connectivity, {m.normals.data() + size_t{t} * n, n});
    }
  }
  return m;
}

RangeBuild build_range(const RangeModel& m, double delta, const GltfBasisOptions& o, std::optional<size_t> fixed_k) {
  const size_t kc = m.pca.components(), n = m.pca.rows;
  const double lambda = kLambdaPerStep2 * delta * delta;
  const bool meshopt = o.compression == GltfCompression::kMeshopt;
  std::vector<Candidate> cand;
  cand.reserve(kc);
  const Base base = choose_base(m, delta, lambda, o.compression);
  // Components in order while one could still pay for itself: its energy
  // above half the cheapest rate seen (the energies fall, the rates do not).
  double cheapest = INFINITY;
  for (size_t j = 0; j < kc; ++j) {
    const bool needed = fixed_k && j < *fixed_k;
    if (!needed && j > 0 && m.pca.singular[j] * m.pca.singular[j] < 0.5 * lambda * cheapest) break;
    cand.push_back(best_component(m, j, delta, lambda, base.scale, o.compression));
    cheapest = std::min(cheapest, cand.back().bits);
  }
  const size_t evaluated = cand.size();
  // K: the minimum of J(K) = sum_{j<K} (error_j + lambda bits_j) + sum_{j>=K} s_j^2.
  const size_t kmax = std::min<size_t>(o.max_targets, evaluated);
  std::vector<double> cost(evaluated + 1, 0.0);  // J(K) less the constant sum of all s_j^2
  for (size_t j = 0; j < evaluated; ++j) {
    const double s2 = m.pca.singular[j] * m.pca.singular[j];
    cost[j + 1] = cost[j] + cand[j].error + lambda * cand[j].bits - s2;
  }
  size_t k = std::min<size_t>(m.span > 1 ? 1 : 0, kmax);
  for (size_t kk = k; kk <= kmax; ++kk) {
    if (cost[kk] < cost[k]) k = kk;
  }
  // Over 64 float weights a key no longer fits one meshopt element (256
  // bytes): K a multiple of the elements a key needs splits it evenly.
  if (meshopt && k > kWeightsPerElement) {
    const size_t parts = (k + kWeightsPerElement - 1) / kWeightsPerElement;
    const size_t down = k - k % parts, up = down + parts;
    if (k % parts) k = up <= kmax && cost[up] < cost[down] ? up : down;
  }
  if (fixed_k) k = std::min(*fixed_k, kmax);
  RangeBuild out;
  out.k = k;
  out.wants_more = k == o.max_targets && evaluated > k && cost[k + 1] < cost[k];

  double weight_bits = 32.0;  // the key's time
  for (size_t j = 0; j < k; ++j) weight_bits += cand[j].weight_bits;
  double interpolation = 0.0;
  const std::vector<uint32_t> keys = choose_keys(cand, k, m.span, lambda * weight_bits, &interpolation);

  io::MorphRange& r = out.range;
  r.first_frame = m.first;
  r.frame_count = m.shown;
  r.scale = base.scale;
  r.translation = m.translation;
  if (o.compression == GltfCompression::kNone) {
    // The coefficients' offsets, in the base.
    std::vector<double> shifted(m.pca.mean);
    for (size_t j = 0; j < k; ++j) {
      for (size_t i = 0; i < n; ++i) shifted[i] += cand[j].offset * m.pca.u_row(j)[i];
    }
    r.base.assign(shifted.begin(), shifted.end());
  } else {
    r.base_quantized = base.quantized;
  }
  double distortion = base.error + m.tail_energy + interpolation;
  for (size_t j = 0; j < kc; ++j) {
    distortion += j < k ? cand[j].error : m.pca.singular[j] * m.pca.singular[j];
  }
  for (size_t j = 0; j < k; ++j) {
    out.report.targets8 += cand[j].target.bits == 8;
    r.targets.push_back(std::move(cand[j].target));
  }
  if (k == 0 && m.span > 1) {
    // A still range still needs its animation (the frame grid): one zero target.
    io::MorphTarget zero;
    zero.bits = o.compression == GltfCompression::kNone ? 32 : 8;
    if (zero.bits == 32) {
      zero.values.assign(n, 0.0f);
    } else {
      zero.quantized.assign(n, 0);
    }
    r.targets.push_back(std::move(zero));
    cand.resize(std::max<size_t>(cand.size(), 1));
    cand[0].weights.assign(m.span, 0.0f);
  }
  for (uint32_t t : keys) {
    r.key_frames.push_back(m.first + t);
    for (size_t j = 0; j < r.targets.size(); ++j) r.weights.push_back(cand[j].weights[t]);
  }
  if (o.normals) fit_normals(m, keys, &r, meshopt);
  out.distortion = distortion;
  out.report.first_frame = m.first;
  out.report.frames = m.shown;
  out.report.targets = static_cast<uint32_t>(r.targets.size());
  out.report.keys = static_cast<uint32_t>(keys.size());
  return out;
}

}  // namespace meshseq::basis::internal
