#include "meshseq/codec/trajectory_klt.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>

#include "meshseq/codec/quantization.h"
#include "meshseq/core/parallel.h"
#include "meshseq/core/target_clones.h"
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

std::vector<SpatialFrame> coefficient_spatial_frames(std::span<int32_t> values, std::vector<Predictors>& predictors,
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

void dequantize_coefficients(std::span<const int32_t> values, uint32_t first, uint32_t last, uint32_t components,
                             uint32_t vertices, float step, float* out, size_t stride) {
  const size_t frame_stride = 3 * size_t{vertices};
  for (uint32_t m = first; m < last; ++m) {
    const int32_t* q = values.data() + (m - first) * frame_stride;
    for (uint32_t a = 0; a < 3 && 3 * m + a < components; ++a) {
      float* row = out + (3 * size_t{m} + a) * stride;
      for (uint32_t v = 0; v < vertices; ++v) row[v] = dequantize(q[3 * size_t{v} + a], step, kFractionBits);
      std::fill(row + vertices, row + stride, 0.0f);
    }
  }
}

namespace {

// Eight floats: one AVX register, two SSE or WASM SIMD ones, or eight
// scalars; each lane is computed as the scalar code would.
typedef float Float8 __attribute__((vector_size(32)));
[[gnu::always_inline]] inline void load8(Float8* v, const float* p) { std::memcpy(v, p, sizeof *v); }

// Frame t's x, y and z of the `width` (at most kSynthesisTile) vertices from
// c on (rows `stride` apart): x = sum over k of bx[k] c[k], in the order of
// k, from 0.
// Inlined into each clone of synthesize_frames(), so compiled for its target.
[[gnu::always_inline]] inline void synthesize_tile(const float* bx, const float* by, const float* bz, const float* c,
                                                   size_t stride, uint32_t components, uint32_t width, float* o) {
  static_assert(kSynthesisTile == 16);
  float ax[16], ay[16], az[16];
  if (width == 16) {
    Float8 x0 = {}, x1 = {}, y0 = {}, y1 = {}, z0 = {}, z1 = {};
    for (uint32_t k = 0; k < components; ++k, c += stride) {
      Float8 c0, c1;
      load8(&c0, c), load8(&c1, c + 8);
      x0 += bx[k] * c0;
      x1 += bx[k] * c1;
      y0 += by[k] * c0;
      y1 += by[k] * c1;
      z0 += bz[k] * c0;
      z1 += bz[k] * c1;
    }
    std::memcpy(ax, &x0, 32), std::memcpy(ax + 8, &x1, 32);
    std::memcpy(ay, &y0, 32), std::memcpy(ay + 8, &y1, 32);
    std::memcpy(az, &z0, 32), std::memcpy(az + 8, &z1, 32);
  } else {
    std::fill_n(ax, 16, 0.0f), std::fill_n(ay, 16, 0.0f), std::fill_n(az, 16, 0.0f);
    for (uint32_t k = 0; k < components; ++k, c += stride) {
      for (uint32_t j = 0; j < width; ++j) {
        ax[j] += bx[k] * c[j];
        ay[j] += by[k] * c[j];
        az[j] += bz[k] * c[j];
      }
    }
  }
  for (uint32_t j = 0; j < width; ++j) {
    o[3 * j] = ax[j];
    o[3 * j + 1] = ay[j];
    o[3 * j + 2] = az[j];
  }
}

}  // namespace

// Cloned for AVX2: the same multiplications and additions in the same order
// (no contraction into fused multiply-adds: -ffp-contract=off), so every
// clone and the WASM build compute the same floats.
MESHSEQ_HOT_CLONES
void synthesize_frames(const float* basis, const float* coefficients, size_t stride, uint32_t n, uint32_t components,
                       uint32_t vertices, uint32_t first, uint32_t last, uint32_t vertex_begin, uint32_t vertex_end,
                       float* out) {
  const size_t frame_stride = 3 * size_t{vertices};
  if (components == 0) {  // a window without components is zero (and its fields are empty)
    for (uint32_t t = first; t < last; ++t) {
      float* o = out + (t - first) * frame_stride;
      std::fill(o + 3 * size_t{vertex_begin}, o + 3 * size_t{vertex_end}, 0.0f);
    }
    return;
  }
  for (uint32_t v0 = vertex_begin; v0 < vertex_end; v0 += kSynthesisTile) {
    const uint32_t width = std::min(kSynthesisTile, vertex_end - v0);
    for (uint32_t t = first; t < last; ++t) {
      const float* bx = basis + size_t{t} * components;
      synthesize_tile(bx, bx + size_t{n} * components, bx + 2 * size_t{n} * components, coefficients + v0, stride,
                      components, width, out + (t - first) * frame_stride + 3 * size_t{v0});
    }
  }
}

std::pair<uint32_t, uint32_t> synthesis_part(uint32_t vertices, uint32_t i, uint32_t parts) {
  const uint32_t tiles = (vertices + kSynthesisTile - 1) / kSynthesisTile;
  return {std::min(vertices, tiles * i / parts * kSynthesisTile),
          std::min(vertices, tiles * (i + 1) / parts * kSynthesisTile)};
}

uint32_t synthesis_parts(uint32_t vertices, uint32_t wanted) {
  return std::max(1u, std::min(wanted, (vertices + kSynthesisTile - 1) / kSynthesisTile));
}

void synthesize_frames(const float* basis, const float* coefficients, size_t stride, uint32_t n, uint32_t components,
                       uint32_t vertices, uint32_t first, uint32_t last, float* out, unsigned threads) {
  const uint32_t parts = synthesis_parts(vertices, threads == 0 ? 2 : threads);
  std::vector<std::function<bool()>> tasks;
  for (uint32_t i = 0; i < parts; ++i) {
    tasks.emplace_back([=] {
      const auto [begin, end] = synthesis_part(vertices, i, parts);
      synthesize_frames(basis, coefficients, stride, n, components, vertices, first, last, begin, end, out);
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

StatusOr<std::unique_ptr<WindowFieldsDecoding>> WindowFieldsDecoding::start(std::vector<uint8_t> payload,
                                                                            const FileHeader& header, uint32_t g,
                                                                            const CodingGraph& graph,
                                                                            std::string context) {
  std::unique_ptr<WindowFieldsDecoding> d(new WindowFieldsDecoding());
  d->payload_ = std::move(payload);
  auto chunk = parse_window_chunk(d->payload_, header, g);
  if (!chunk.ok()) return std::move(chunk).take_status().context(context);
  const WindowChunk& c = d->chunk_ = *chunk;
  if (c.components == 0 && (!c.basis.empty() || !c.first.empty() || !c.second.empty())) {
    return Corrupt("{}: window without components has streams of {}, {} and {} bytes", context, c.basis.size(),
                   c.first.size(), c.second.size());
  }
  const std::array<uint32_t, 2> frames = {c.first_stream, c.coefficient_frames() - c.first_stream};
  const std::array<std::span<const uint8_t>, 2> bytes = {c.first, c.second};
  for (int s = 0; s < 2; ++s) {
    if (frames[s] == 0 && !bytes[s].empty()) {
      return Corrupt("{}: coefficient stream {} has {} bytes and no frames", context, s + 1, bytes[s].size());
    }
  }
  d->graph_ = &graph;
  d->context_ = std::move(context);
  WindowFields& f = d->fields;
  f.window = g;
  f.frames = c.frames;
  f.components = c.components;
  f.vertices = header.vertex_count;
  f.stride = (size_t{f.vertices} + kSynthesisTile - 1) / kSynthesisTile * kSynthesisTile;
  f.coefficients.resize(size_t{f.components} * f.stride);
  d->basis_.rows = 3 * c.frames;
  d->basis_.components = c.components;
  return d;
}

void WindowFieldsDecoding::run_part(uint32_t part) {
  const WindowChunk& c = chunk_;
  if (c.components == 0) return;
  if (part == kBasisPart) {
    ok_[part] = decode_basis(c.basis, &basis_, &basis_fault_);
    if (ok_[part]) fields.basis = basis_.dequantized();
    return;
  }
  // Coefficient stream `part + 1`: its frames decoded, then dequantized
  // into the fields of their components.
  const auto [m0, m1] = stream_frames(part + 1);
  if (m0 == m1) return;
  HugeBuffer<int32_t> values((m1 - m0) * 3 * size_t{fields.vertices});  // every value decoded before it is read
  std::vector<Predictors> predictors(m1 - m0);
  const std::vector<SpatialFrame> frames =
      coefficient_spatial_frames(values, predictors, 0, m1 - m0, fields.vertices, nullptr, c.step);
  ok_[part] = decode_spatial(part == 0 ? c.first : c.second, frames, *graph_, part == 0);
  if (ok_[part]) {
    dequantize_coefficients(values, m0, m1, c.components, fields.vertices, c.step, fields.coefficients.data(),
                            fields.stride);
  }
}

std::pair<uint32_t, uint32_t> WindowFieldsDecoding::stream_frames(uint32_t part) const {
  return part == 1 ? std::pair<uint32_t, uint32_t>{0, chunk_.first_stream}
                   : std::pair<uint32_t, uint32_t>{chunk_.first_stream, chunk_.coefficient_frames()};
}

Status WindowFieldsDecoding::finish() {
  const WindowChunk& c = chunk_;
  if (!ok_[kBasisPart]) {
    return Corrupt("{}: basis stream corrupt{}: {}", context_,
                   basis_fault_.frame >= 0 ? " at component " + std::to_string(basis_fault_.frame) : std::string(),
                   basis_fault_.what);
  }
  for (uint32_t s = 0; s < 2; ++s) {
    if (ok_[s]) continue;
    // Decoded again, to say where it failed.
    const auto [m0, m1] = stream_frames(s + 1);
    std::vector<int32_t> values((m1 - m0) * 3 * size_t{fields.vertices});
    std::vector<Predictors> predictors(m1 - m0);
    const std::vector<SpatialFrame> frames =
        coefficient_spatial_frames(values, predictors, 0, m1 - m0, fields.vertices, nullptr, c.step);
    const StreamFault f = diagnose_spatial(s == 0 ? c.first : c.second, frames, *graph_, s == 0);
    const int64_t frame = f.frame >= 0 ? f.frame + m0 : -1;
    std::string at = frame >= 0 ? fmt::format(" at coefficient frame {}", frame) : std::string(" at its end");
    if (f.vertex >= 0) at += fmt::format(", vertex {}", f.vertex);
    if (f.axis >= 0) at += fmt::format(", {}", "xyz"[f.axis]);
    return Corrupt("{}: coefficient stream {} corrupt{}: {}", context_, s + 1, at, f.what);
  }
  return {};
}

}  // namespace meshseq::codec
