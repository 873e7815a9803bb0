#include "meshseq/codec/trajectory_klt.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <functional>

#include "meshseq/codec/quantization.h"
#include "meshseq/core/parallel.h"
#include "meshseq/entropy/integer_coder.h"
#include "meshseq/entropy/range_coder.h"

namespace meshseq::codec {
namespace {

// 2^(i/8), i = 0..7, as float literals: the same float on every platform.
constexpr std::array<float, 8> kEighthOctaves = {1.0f,        1.09050773f, 1.18920712f, 1.29683955f,
                                                 1.41421356f, 1.54221083f, 1.68179283f, 1.83400809f};

constexpr int kBasisContexts = 5;
int basis_context(int64_t previous_residual) {
  const int64_t m = std::llabs(previous_residual);
  return m == 0 ? 0 : m == 1 ? 1 : m < 4 ? 2 : m < 16 ? 3 : 4;
}

// The prediction of entry i of a component from the entries before it in
// its axis's segment (`i0` the segment's first entry).
int64_t basis_prediction(const int32_t* v, size_t i, size_t i0, int order) {
  const size_t d = i - i0;
  if (order == 0 || d == 0) return 0;
  if (order == 1 || d == 1) return v[i - 1];
  return 2 * int64_t{v[i - 1]} - v[i - 2];
}

struct BasisModels {
  entropy::SIntModel exponent;
  entropy::TreeModel<2> order;
  std::array<entropy::SIntModel, kBasisContexts> residual;
};

// Vertices per tile of the synthesis: the tile's accumulators stay in
// registers while the basis row runs over the components.
constexpr uint32_t kTile = 32;

}  // namespace

float basis_step(int32_t exponent) {
  const int32_t octave = exponent >= 0 ? exponent / 8 : -((-exponent + 7) / 8);
  return std::ldexp(kEighthOctaves[static_cast<size_t>(exponent - 8 * octave)], octave);
}

std::vector<float> QuantizedBasis::dequantized() const {
  std::vector<float> out(size_t{rows} * components);
  for (uint32_t k = 0; k < components; ++k) {
    const float step = basis_step(exponents[k]);
    const int32_t* v = values.data() + size_t{k} * rows;
    for (uint32_t r = 0; r < rows; ++r) out[size_t{r} * components + k] = static_cast<float>(v[r]) * step;
  }
  return out;
}

uint8_t best_basis_order(std::span<const int32_t> values, uint32_t segment) {
  uint8_t best = 0;
  int64_t best_cost = INT64_MAX;
  for (int order = 0; order < 3; ++order) {
    int64_t cost = 0;
    for (size_t i = 0; i < values.size(); ++i) {
      cost += std::llabs(values[i] - basis_prediction(values.data(), i, i - i % segment, order));
    }
    if (cost < best_cost) best_cost = cost, best = static_cast<uint8_t>(order);
  }
  return best;
}

std::vector<uint8_t> encode_basis(const QuantizedBasis& b) {
  entropy::RangeEncoder enc;
  BasisModels m;
  const uint32_t segment = b.rows / 3;
  int32_t previous_exponent = 0;
  for (uint32_t k = 0; k < b.components; ++k) {
    m.exponent.encode(enc, b.exponents[k] - previous_exponent);
    previous_exponent = b.exponents[k];
    m.order.encode(enc, b.orders[k]);
    const int32_t* v = b.values.data() + size_t{k} * b.rows;
    int64_t previous = 0;
    for (size_t i = 0; i < b.rows; ++i) {
      const int64_t r = v[i] - basis_prediction(v, i, i - i % segment, b.orders[k]);
      m.residual[static_cast<size_t>(basis_context(previous))].encode(enc, static_cast<int32_t>(r));
      previous = r;
    }
  }
  return enc.finish();
}

bool decode_basis(std::span<const uint8_t> bytes, QuantizedBasis* b, StreamFault* fault) {
  entropy::RangeDecoder dec(bytes);
  BasisModels m;
  const uint32_t segment = b->rows / 3;
  b->exponents.assign(b->components, 0);
  b->orders.assign(b->components, 0);
  b->values.assign(size_t{b->components} * b->rows, 0);
  int32_t exponent = 0;
  for (uint32_t k = 0; k < b->components; ++k) {
    int32_t d = 0;
    if (!m.exponent.decode(dec, &d) || std::abs(int64_t{exponent} + d) > kMaxBasisExponent) {
      *fault = {"basis step exponent out of range", k};
      return false;
    }
    exponent += d;
    b->exponents[k] = exponent;
    const uint32_t order = m.order.decode(dec);
    if (order > 2) {
      *fault = {"basis prediction order " + std::to_string(order), k};
      return false;
    }
    b->orders[k] = static_cast<uint8_t>(order);
    int32_t* v = b->values.data() + size_t{k} * b->rows;
    int64_t previous = 0;
    for (size_t i = 0; i < b->rows; ++i) {
      int32_t r = 0;
      const bool ok = m.residual[static_cast<size_t>(basis_context(previous))].decode(dec, &r);
      const int64_t value = r + basis_prediction(v, i, i - i % segment, static_cast<int>(order));
      if (!ok || std::llabs(value) > kMaxBasisValue) {
        *fault = {"basis entry " + std::to_string(i) + " out of range", k};
        return false;
      }
      v[i] = static_cast<int32_t>(value);
      previous = r;
    }
    if (dec.overrun()) {
      *fault = {"it reads past its end (truncated)", k};
      return false;
    }
  }
  if (!dec.finished_exactly()) {
    *fault = end_fault(dec, bytes.size());
    return false;
  }
  return true;
}

uint32_t first_stream_frames(uint32_t frames) { return (frames + 1) / 2; }

std::vector<SpatialFrame> coefficient_spatial_frames(std::vector<int32_t>& values, std::vector<Predictors>& predictors,
                                                     uint32_t first, uint32_t last, uint32_t vertices,
                                                     const float* input, float step) {
  const size_t stride = 3 * size_t{vertices};
  std::vector<SpatialFrame> frames(last - first);
  for (uint32_t m = first; m < last; ++m) {
    SpatialFrame& f = frames[m - first];
    f.values = values.data() + m * stride;
    f.predictors = &predictors[m];
    f.ref = m > first ? values.data() + (m - 1) * stride : nullptr;
    if (input) f.input = input + m * stride;
    f.step = {step, step, step};
  }
  return frames;
}

std::vector<float> dequantize_coefficients(std::span<const int32_t> values, uint32_t components, uint32_t vertices,
                                           float step) {
  std::vector<float> c(size_t{components} * vertices);
  for (uint32_t k = 0; k < components; ++k) {
    const int32_t* q = values.data() + size_t{k / 3} * 3 * vertices + k % 3;
    float* out = c.data() + size_t{k} * vertices;
    for (uint32_t v = 0; v < vertices; ++v) out[v] = dequantize(q[3 * size_t{v}], step, kFractionBits);
  }
  return c;
}

void synthesize_window(std::span<const float> basis, std::span<const float> coefficients, uint32_t n,
                       uint32_t components, uint32_t vertices, uint32_t vertex_begin, uint32_t vertex_end, float* out) {
  const size_t stride = 3 * size_t{vertices};
  const uint32_t rows = 3 * n;
  for (uint32_t v0 = vertex_begin; v0 < vertex_end; v0 += kTile) {
    const uint32_t width = std::min(kTile, vertex_end - v0);
    for (uint32_t r = 0; r < rows; ++r) {
      float acc[kTile] = {};
      const float* b = basis.data() + size_t{r} * components;
      const float* c = coefficients.data() + v0;
      if (width == kTile) {
        for (uint32_t k = 0; k < components; ++k, c += vertices) {
          const float bk = b[k];
          for (uint32_t j = 0; j < kTile; ++j) acc[j] += bk * c[j];
        }
      } else {
        for (uint32_t k = 0; k < components; ++k, c += vertices) {
          const float bk = b[k];
          for (uint32_t j = 0; j < width; ++j) acc[j] += bk * c[j];
        }
      }
      float* o = out + size_t{r % n} * stride + 3 * size_t{v0} + r / n;
      for (uint32_t j = 0; j < width; ++j) o[3 * size_t{j}] = acc[j];
    }
  }
}

void synthesize_window(std::span<const float> basis, std::span<const float> coefficients, uint32_t n,
                       uint32_t components, uint32_t vertices, float* out, unsigned threads) {
  // Vertex ranges of whole tiles, one task each.
  const uint32_t tiles = (vertices + kTile - 1) / kTile;
  const uint32_t tasks_wanted = std::max(1u, std::min<uint32_t>(threads == 0 ? 2 : threads, tiles));
  std::vector<std::function<bool()>> tasks;
  for (uint32_t i = 0; i < tasks_wanted; ++i) {
    const uint32_t begin = std::min(vertices, tiles * i / tasks_wanted * kTile);
    const uint32_t end = std::min(vertices, tiles * (i + 1) / tasks_wanted * kTile);
    tasks.emplace_back([=] {
      synthesize_window(basis, coefficients, n, components, vertices, begin, end, out);
      return true;
    });
  }
  run_all(tasks, {}, threads);
}

GofReport window_report(const WindowChunk& w, uint64_t chunk_bytes) {
  GofReport r;
  r.first_frame = w.first_frame;
  r.frames = w.frames;
  r.bytes = chunk_bytes;
  r.steps.lf = {w.step, w.step, w.step};
  r.components = w.components;
  r.basis_bytes = w.basis.size();
  r.coefficient_bytes = w.first.size() + w.second.size();
  return r;
}

Status decode_window(std::span<const uint8_t> payload, const FileHeader& header, uint32_t g, const CodingGraph& graph,
                     unsigned threads, const std::string& context, HugeVector<float>& frames) {
  auto chunk = parse_window_chunk(payload, header, g);
  if (!chunk.ok()) return std::move(chunk).take_status().context(context);
  const WindowChunk& c = *chunk;
  const uint32_t n = c.frames, k_count = c.components, vertices = header.vertex_count;
  frames.resize(size_t{n} * 3 * vertices);
  if (k_count == 0) {
    if (!c.basis.empty() || !c.first.empty() || !c.second.empty()) {
      return Corrupt("{}: window without components has streams of {}, {} and {} bytes", context, c.basis.size(),
                     c.first.size(), c.second.size());
    }
    std::fill(frames.begin(), frames.end(), 0.0f);
    return {};
  }
  QuantizedBasis basis;
  basis.rows = 3 * n;
  basis.components = k_count;
  StreamFault fault;
  if (!decode_basis(c.basis, &basis, &fault)) {
    return Corrupt("{}: basis stream corrupt{}: {}", context,
                   fault.frame >= 0 ? " at component " + std::to_string(fault.frame) : std::string(), fault.what);
  }
  const uint32_t m_count = c.coefficient_frames();
  std::vector<int32_t> values(size_t{m_count} * 3 * vertices);
  std::vector<Predictors> predictors(m_count);
  const std::array<std::vector<SpatialFrame>, 2> streams = {
      coefficient_spatial_frames(values, predictors, 0, c.first_stream, vertices, nullptr, c.step),
      coefficient_spatial_frames(values, predictors, c.first_stream, m_count, vertices, nullptr, c.step)};
  const std::array<std::span<const uint8_t>, 2> bytes = {c.first, c.second};
  for (int s = 0; s < 2; ++s) {
    if (streams[s].empty() && !bytes[s].empty()) {
      return Corrupt("{}: coefficient stream {} has {} bytes and no frames", context, s + 1, bytes[s].size());
    }
  }
  std::array<bool, 2> decoded = {true, true};
  std::vector<std::function<bool()>> tasks;
  for (int s = 0; s < 2; ++s) {
    if (streams[s].empty()) continue;
    tasks.emplace_back([&, s] { return decoded[s] = decode_spatial(bytes[s], streams[s], graph, s == 0); });
  }
  if (!run_all(tasks, {}, threads)) {
    const int s = decoded[0] ? 1 : 0;
    const StreamFault f = diagnose_spatial(bytes[s], streams[s], graph, s == 0);
    const int64_t frame = f.frame >= 0 ? f.frame + (s == 0 ? 0 : c.first_stream) : -1;
    std::string at = frame >= 0 ? fmt::format(" at coefficient frame {}", frame) : std::string(" at its end");
    if (f.vertex >= 0) at += fmt::format(", vertex {}", f.vertex);
    if (f.axis >= 0) at += fmt::format(", {}", "xyz"[f.axis]);
    return Corrupt("{}: coefficient stream {} corrupt{}: {}", context, s + 1, at, f.what);
  }
  const std::vector<float> b = basis.dequantized();
  const std::vector<float> coefficients = dequantize_coefficients(values, k_count, vertices, c.step);
  synthesize_window(b, coefficients, n, k_count, vertices, frames.data(), threads);
  return {};
}

}  // namespace meshseq::codec
