#include "meshseq/codec/compensation_encoder.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "meshseq/codec/paper_coefficient_coder.h"
#include "meshseq/core/parallel.h"

namespace meshseq::codec {
namespace {

// At most this many frames of a trajectory enter the clustering: motion is
// smooth in time, so a subsample separates the clusters as well as every
// frame does, at a fraction of the cost (a whole-sequence GOF has hundreds).
constexpr size_t kMaxFeatureFrames = 16;

// The frames sampled (evenly spaced over 1..count-1, the last one included).
std::vector<size_t> feature_frames(size_t count) {
  std::vector<size_t> t;
  const size_t n = count - 1;
  const size_t m = std::min(n, kMaxFeatureFrames);
  for (size_t k = 1; k <= m; ++k) t.push_back((k * n) / m);
  return t;
}

// Trajectory features: for each vertex, the displacements at the sampled
// frames (3 per frame).
std::vector<float> trajectory_features(std::span<const float> frames, size_t stride,
                                       std::span<const uint32_t> reference, size_t* dims_out) {
  const size_t vertices = stride / 3;
  const std::vector<size_t> sampled = feature_frames(reference.size());
  const size_t dims = 3 * sampled.size();
  std::vector<float> f(vertices * dims);
  for (size_t k = 0; k < sampled.size(); ++k) {
    const size_t t = sampled[k];
    const float* cur = frames.data() + t * stride;
    const float* ref = frames.data() + size_t{reference[t]} * stride;
    for (size_t i = 0; i < vertices; ++i) {
      for (int a = 0; a < 3; ++a) f[i * dims + 3 * k + a] = cur[3 * i + a] - ref[3 * i + a];
    }
  }
  *dims_out = dims;
  return f;
}

double distance_sq(const float* a, const double* b, size_t dims) {
  double s = 0.0;
  for (size_t d = 0; d < dims; ++d) {
    const double e = a[d] - b[d];
    s += e * e;
  }
  return s;
}

// The squared distances from `a` to k centres stored transposed (centre c's
// coordinate d at t[d * k + c]); K = k known at compile time, or 0.
template <size_t K>
void squared_distances(const float* a, const double* t, size_t dims, double* out, size_t k = K) {
  constexpr size_t kLanes = K ? K : 64;
  double s[kLanes] = {};
  for (size_t d = 0; d < dims; ++d) {
    const double x = a[d];
    const double* row = t + d * k;
    for (size_t c = 0; c < (K ? K : k); ++c) {
      const double e = x - row[c];
      s[c] += e * e;
    }
  }
  for (size_t c = 0; c < (K ? K : k); ++c) out[c] = s[c];
}

}  // namespace

std::vector<uint8_t> cluster_trajectories(std::span<const float> frames, size_t stride,
                                          std::span<const uint32_t> reference, uint32_t clusters, unsigned threads) {
  const size_t vertices = stride / 3;
  std::vector<uint8_t> label(vertices, 0);
  if (clusters <= 1 || vertices <= 1 || reference.size() < 2) return label;
  size_t dims = 0;
  const std::vector<float> feat = trajectory_features(frames, stride, reference, &dims);
  const size_t k = std::min<size_t>(clusters, vertices);

  // k-means++ seeding with a fixed seed: deterministic output.
  std::mt19937_64 rng(0x6d657368);
  std::vector<double> centre(k * dims);
  std::vector<double> best(vertices, std::numeric_limits<double>::infinity());
  size_t first = rng() % vertices;
  for (size_t d = 0; d < dims; ++d) centre[d] = feat[first * dims + d];
  for (size_t c = 1; c < k; ++c) {
    double total = 0.0;
    for (size_t i = 0; i < vertices; ++i) {
      best[i] = std::min(best[i], distance_sq(&feat[i * dims], &centre[(c - 1) * dims], dims));
      total += best[i];
    }
    size_t pick = 0;
    if (total > 0.0) {
      double r = std::uniform_real_distribution<double>(0.0, total)(rng), acc = 0.0;
      for (pick = 0; pick + 1 < vertices; ++pick) {
        acc += best[pick];
        if (acc >= r) break;
      }
    } else {
      pick = (first + c) % vertices;
    }
    for (size_t d = 0; d < dims; ++d) centre[c * dims + d] = feat[pick * dims + d];
  }

  // Lloyd iterations until the labels stop changing.
  std::vector<double> sum(k * dims);
  std::vector<size_t> members(k);
  std::vector<double> transposed(dims * k);  // centre[c][d] at [d][c]
  for (int iteration = 0; iteration < 20; ++iteration) {
    bool changed = iteration == 0;
    std::vector<double> nearest(vertices);
    for (size_t c = 0; c < k; ++c) {
      for (size_t d = 0; d < dims; ++d) transposed[d * k + c] = centre[c * dims + d];
    }
    // The assignment, in two halves at once (each vertex on its own: the
    // same labels with any split).
    std::atomic<bool> moved{false};
    auto assign = [&](size_t begin, size_t end) {
      double dist[64];
      bool any = false;
      for (size_t i = begin; i < end; ++i) {
        // The distances to every centre at once (a vector lane per centre),
        // each summed over d in order: equal to distance_sq() bit for bit.
        if (k == 4) {
          squared_distances<4>(&feat[i * dims], transposed.data(), dims, dist);
        } else {
          squared_distances<0>(&feat[i * dims], transposed.data(), dims, dist, k);
        }
        double bd = std::numeric_limits<double>::infinity();
        uint8_t bl = 0;
        for (size_t c = 0; c < k; ++c) {
          if (dist[c] < bd) bd = dist[c], bl = static_cast<uint8_t>(c);
        }
        nearest[i] = bd;
        if (bl != label[i]) label[i] = bl, any = true;
      }
      if (any) moved = true;
      return true;
    };
    const size_t half = vertices / 2;
    std::vector<std::function<bool()>> halves = {[&] { return assign(0, half); },
                                                 [&] { return assign(half, vertices); }};
    if (vertices >= 4096) {
      run_all(halves, {}, threads);
    } else {
      assign(0, vertices);
    }
    changed = changed || moved;
    if (!changed) break;
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(members.begin(), members.end(), 0);
    for (size_t i = 0; i < vertices; ++i) {
      ++members[label[i]];
      double* row = &sum[label[i] * dims];
      const float* x = &feat[i * dims];
      for (size_t d = 0; d < dims; ++d) row[d] += x[d];
    }
    for (size_t c = 0; c < k; ++c) {
      if (members[c] == 0) {
        // Empty cluster: restart it on the vertex worst served.
        size_t worst = static_cast<size_t>(std::max_element(nearest.begin(), nearest.end()) - nearest.begin());
        nearest[worst] = 0.0;
        for (size_t d = 0; d < dims; ++d) centre[c * dims + d] = feat[worst * dims + d];
        continue;
      }
      for (size_t d = 0; d < dims; ++d) centre[c * dims + d] = sum[c * dims + d] / static_cast<double>(members[c]);
    }
  }
  return label;
}

Displacements estimate_displacements(std::span<const float> frames, size_t stride, std::span<const uint32_t> reference,
                                     std::span<const uint8_t> labels, uint32_t clusters, float step) {
  const size_t vertices = stride / 3;
  Displacements d;
  d.clusters = clusters;
  d.frames = static_cast<uint32_t>(reference.size());
  d.step = step;
  d.q.assign(size_t{d.frames} * clusters * 3, 0);
  std::vector<double> sum(size_t{clusters} * 3);
  std::vector<size_t> members(clusters, 0);
  for (size_t i = 0; i < vertices; ++i) ++members[clusters == 1 ? 0 : labels[i]];
  for (uint32_t t = 1; t < d.frames; ++t) {
    std::fill(sum.begin(), sum.end(), 0.0);
    const float* cur = frames.data() + size_t{t} * stride;
    const float* ref = frames.data() + size_t{reference[t]} * stride;
    for (size_t i = 0; i < vertices; ++i) {
      const size_t c = clusters == 1 ? 0 : labels[i];
      for (int a = 0; a < 3; ++a) sum[c * 3 + a] += double{cur[3 * i + a]} - double{ref[3 * i + a]};
    }
    for (uint32_t c = 0; c < clusters; ++c) {
      for (int a = 0; a < 3; ++a) {
        const double mean = members[c] ? sum[c * 3 + a] / static_cast<double>(members[c]) : 0.0;
        d.q[(size_t{t} * clusters + c) * 3 + static_cast<size_t>(a)] = static_cast<int32_t>(
            std::clamp(std::nearbyint(mean / step), -double{kMaxQuantized}, double{kMaxQuantized}));
      }
    }
  }
  return d;
}

}  // namespace meshseq::codec
