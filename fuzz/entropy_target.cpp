// Fuzz target: the entropy decoders alone, without the container around
// them (no CRC stands in the way of mutations). The first byte picks:
//   0  one GOF chunk payload (decode_gof_payload, then reconstruct_gof), for a
//      header, connectivity and decoder state described by the next bytes;
//   1  the coefficient decoders called directly (decode_hf_level,
//      decode_lf_frames, decode_spatial) on a layout from the input;
//   2  the range decoder and its integer models on a symbol program;
//   3  that program's values encoded then decoded (must round-trip).
#include <algorithm>
#include <cmath>

#include "fuzz_common.h"
#include "fuzz_targets.h"
#include "meshseq/codec/gof_coder.h"
#include "meshseq/codec/paper_coefficient_coder.h"
#include "meshseq/codec/reconstruction.h"
#include "meshseq/codec/spatial_coder.h"
#include "meshseq/entropy/integer_coder.h"

namespace meshseq::fuzz {
namespace {

using namespace meshseq::codec;
using entropy::BitModel;
using entropy::RangeDecoder;
using entropy::RangeEncoder;

constexpr uint32_t kMaxVertices = 48;

Connectivity read_triangles(Bytes& in, uint32_t vertices) {
  Connectivity c;
  c.vertex_count = vertices;
  const uint32_t n = in.u8() % 64;
  for (uint32_t f = 0; f < n; ++f) {
    Triangle t;
    for (uint32_t& v : t) v = in.u8() % vertices;
    c.triangles.push_back(t);
  }
  return c;
}

void check_values(std::span<const int32_t> q, int64_t bound) {
  for (int32_t v : q) FUZZ_CHECK(v <= bound && v >= -bound, "decoded value {} beyond {}", v, bound);
}

// Mode 0. The parameter bytes are written by fuzz/make_corpus.cpp from real
// files (keep the two in step).
void gof_payload(Bytes& in) {
  FileHeader h;
  h.vertex_count = 1 + in.u8() % kMaxVertices;
  h.levels = static_cast<uint8_t>(in.u8() % 5);
  const uint32_t gof = (1 + in.u8() % 4) << h.levels;
  h.frame_count = 1 + in.u16() % (8 * gof);
  h.gof_size = std::min(gof, h.frame_count);
  h.clusters = static_cast<uint8_t>(1 + in.u8() % 8);
  const uint8_t flags = in.u8();
  h.profile = flags & 1 ? Profile::kPaper : Profile::kDefault;
  h.compensation = flags & 2;
  h.lookahead_reference = (flags >> 2) & 1;
  h.cubic = flags & 8;
  const uint32_t g = in.u8() % h.gof_count();
  const DecodeDepth depth = static_cast<DecodeDepth>(in.u8() % 4);
  const Connectivity c = read_triangles(in, h.vertex_count);
  h.face_count = static_cast<uint32_t>(c.triangles.size());
  std::vector<uint8_t> previous_labels;
  if (flags & 16) {
    for (uint32_t i = 0; i < h.vertex_count; ++i) previous_labels.push_back(static_cast<uint8_t>(in.u8() % h.clusters));
  }
  const size_t stride = size_t{h.vertex_count} * 3;
  std::vector<float> first_frame;
  if (g > 0) {
    // The decoder's frame 0 is a dequantized value: finite or infinite,
    // never NaN.
    for (size_t i = 0; i < stride; ++i) {
      const float x = flags & 32 ? in.f32() : 0.0f;
      first_frame.push_back(std::isnan(x) ? 0.0f : x);
    }
  }
  const CodingGraph graph = coding_graph_for(h, c, {});
  const std::span<const uint8_t> payload = in.rest();
  auto p = decode_gof_payload(payload, h, g, previous_labels, graph, first_frame, depth);
  if (!p.ok()) {
    check_failure(p.status());
    return;
  }
  const GofLayout layout = gof_layout_for(h, g);
  FUZZ_CHECK(p->frames == layout.frames && p->has_lookahead == layout.has_lookahead, "GOF framing differs");
  FUZZ_CHECK(p->steps.hf.size() == h.levels, "HF steps of {} levels", p->steps.hf.size());
  if (p->cluster_mode == ClusterMode::kNew && depth >= DecodeDepth::kLabels) {
    FUZZ_CHECK(p->labels.size() == h.vertex_count, "{} labels", p->labels.size());
    for (uint8_t l : p->labels) FUZZ_CHECK(l < h.clusters, "label {} of {} clusters", l, h.clusters);
  }
  if (depth < DecodeDepth::kLowFrequency) return;
  FUZZ_CHECK(p->q.size() == (size_t{layout.frames} + 1) * stride, "value buffer of {}", p->q.size());
  check_values(p->q, h.profile == Profile::kPaper ? kMaxQuantized : kMaxSpatialValue);
  if (depth != DecodeDepth::kAll) return;
  check_values(p->displacements.q, kMaxQuantized);
  std::span<const uint8_t> labels;
  if (p->cluster_mode == ClusterMode::kNew) labels = p->labels;
  if (p->cluster_mode == ClusterMode::kPrevious) {
    FUZZ_CHECK(previous_labels.size() == h.vertex_count, "kPrevious accepted without labels");
    labels = previous_labels;
  }
  std::vector<float> out((size_t{layout.frames} + 1) * stride);
  reconstruct_gof(layout, *p, value_shift(h), labels, first_frame, out);
}

// A permutation of 0..n-1 from the input (Fisher-Yates).
std::vector<uint32_t> read_order(Bytes& in, uint32_t n) {
  std::vector<uint32_t> order(n);
  for (uint32_t i = 0; i < n; ++i) order[i] = i;
  if (in.flag()) {
    for (uint32_t i = n; i > 1; --i) std::swap(order[i - 1], order[in.u8() % i]);
  }
  return order;
}

// Mode 1.
void coefficient_decoders(Bytes& in) {
  const uint32_t vertices = 1 + in.u8() % kMaxVertices;
  const uint32_t levels = in.u8() % 6;
  const bool lookahead = in.flag();
  const uint32_t frames = lookahead ? (1 + in.u8() % 3) << levels : 1 + in.u8() % 64;
  const GofLayout layout = make_gof_layout(frames, levels, lookahead, in.flag());
  const size_t stride = size_t{vertices} * 3;
  std::vector<int32_t> q((size_t{frames} + 1) * stride, 0);
  const uint8_t which = in.u8() % 3;
  if (which == 0 && levels > 0) {
    const std::vector<uint32_t> order = read_order(in, vertices);
    const uint32_t level = 1 + in.u8() % levels;
    if (decode_hf_level(in.rest(), q, stride, layout.hf[level - 1], order)) check_values(q, kMaxQuantized);
  } else if (which == 1) {
    const std::vector<uint32_t> order = read_order(in, vertices);
    if (decode_lf_frames(in.rest(), q, stride, chunk_lf_frames(layout, in.flag()), order)) {
      check_values(q, kMaxQuantized);
    }
  } else {
    const Connectivity c = read_triangles(in, vertices);
    const CodingGraph graph = make_breadth_first_graph(c);
    GofPayload g;
    g.index = in.flag() ? 0 : 1;
    g.frames = frames;
    g.q.assign(q.begin(), q.end());
    g.steps.lf = {1.0f, 1.0f, 1.0f};
    g.steps.hf.assign(levels, {1.0f, 1.0f, 1.0f});
    const bool lf = levels == 0 || in.flag();
    std::vector<int32_t> reference;
    if (lf && in.flag()) {
      for (size_t i = 0; i < stride; ++i) reference.push_back(static_cast<int8_t>(in.u8()) * 16);
    }
    const std::vector<SpatialFrame> sf = lf ? lf_spatial_frames(g, layout, stride, reference, nullptr, nullptr)
                                            : hf_spatial_frames(g, layout, 1 + in.u8() % levels, stride, nullptr);
    if (decode_spatial(in.rest(), sf, graph, lf)) {
      check_values(g.q, kMaxSpatialValue);
      for (const Predictors& p : g.predictors) {
        for (uint8_t id : p) FUZZ_CHECK(id < kPredictorCount, "predictor {}", id);
      }
    }
  }
}

// Modes 2 and 3: a program of up to 32 symbol kinds, run in a loop.
struct Models {
  std::array<BitModel, 16> bits{};
  std::array<entropy::UIntModel, 4> uints{};
  std::array<entropy::SIntModel, 4> sints{};
  entropy::TreeModel<3> tree;
};

std::vector<uint8_t> read_program(Bytes& in) {
  std::vector<uint8_t> program;
  const uint32_t n = 1 + in.u8() % 32;
  for (uint32_t i = 0; i < n; ++i) program.push_back(in.u8());
  return program;
}

// Decodes one symbol of kind `op`; checks its range.
uint64_t decode_symbol(RangeDecoder& dec, Models& m, uint8_t op, bool* corrupt) {
  const uint32_t arg = op >> 3;
  switch (op % 5) {
    case 0:
      return static_cast<uint64_t>(dec.decode(m.bits[arg % 16]));
    case 1: {
      const int n = 1 + static_cast<int>(arg % 24);
      const uint32_t v = dec.decode_raw(n);
      FUZZ_CHECK(v < (uint32_t{1} << n), "raw value {} of {} bits", v, n);
      return v;
    }
    case 2: {
      uint32_t v = 0;
      *corrupt = !m.uints[arg % 4].decode(dec, &v);
      return v;
    }
    case 3: {
      int32_t v = 0;
      *corrupt = !m.sints[arg % 4].decode(dec, &v);
      return static_cast<uint32_t>(v);
    }
    default: {
      const uint32_t v = m.tree.decode(dec);
      FUZZ_CHECK(v < 8, "tree symbol {}", v);
      return v;
    }
  }
}

void encode_symbol(RangeEncoder& enc, Models& m, uint8_t op, uint64_t value) {
  const uint32_t arg = op >> 3;
  switch (op % 5) {
    case 0:
      enc.encode(m.bits[arg % 16], static_cast<int>(value & 1));
      break;
    case 1: {
      const int n = 1 + static_cast<int>(arg % 24);
      enc.encode_raw(static_cast<uint32_t>(value) & ((uint32_t{1} << n) - 1), n);
      break;
    }
    case 2:
      m.uints[arg % 4].encode(enc, static_cast<uint32_t>(value));
      break;
    case 3:
      m.sints[arg % 4].encode(enc, static_cast<int32_t>(static_cast<uint32_t>(value)));
      break;
    default:
      m.tree.encode(enc, static_cast<uint32_t>(value & 7));
      break;
  }
}

uint64_t canonical(uint8_t op, uint64_t value) {
  const uint32_t arg = op >> 3;
  switch (op % 5) {
    case 0:
      return value & 1;
    case 1:
      return value & ((uint64_t{1} << (1 + arg % 24)) - 1);
    case 2:
    case 3:
      return value & 0xFFFFFFFFu;
    default:
      return value & 7;
  }
}

void range_decoder(Bytes& in) {
  const std::vector<uint8_t> program = read_program(in);
  const std::span<const uint8_t> stream = in.rest();
  RangeDecoder dec(stream);
  Models m;
  // Past the end the decoder reads zeros: the loop stops on overrun (the
  // check a real decoder makes), at the latest after 8 symbols per byte.
  const size_t limit = 64 + 8 * stream.size();
  for (size_t i = 0; i < limit && !dec.overrun(); ++i) {
    bool corrupt = false;
    decode_symbol(dec, m, program[i % program.size()], &corrupt);
    FUZZ_CHECK(dec.position() <= dec.size(), "position {} past {}", dec.position(), dec.size());
    if (corrupt) break;
  }
}

void range_round_trip(Bytes& in) {
  const std::vector<uint8_t> program = read_program(in);
  std::vector<uint64_t> values;
  while (in.remaining() > 0 && values.size() < 4096) {
    const uint8_t op = program[values.size() % program.size()];
    uint64_t v = in.u8();
    // Mostly small values, sometimes any 32 bits (the models' extremes).
    if (v >= 0xF0) v = in.u32();
    values.push_back(canonical(op, v));
  }
  RangeEncoder enc;
  Models em;
  for (size_t i = 0; i < values.size(); ++i) encode_symbol(enc, em, program[i % program.size()], values[i]);
  const std::vector<uint8_t> bytes = enc.finish();
  RangeDecoder dec(bytes);
  Models dm;
  for (size_t i = 0; i < values.size(); ++i) {
    const uint8_t op = program[i % program.size()];
    bool corrupt = false;
    uint64_t v = decode_symbol(dec, dm, op, &corrupt);
    // The unsigned model codes up to 2^32 - 1; the signed one any int32.
    FUZZ_CHECK(!corrupt, "symbol {} (kind {}) does not decode", i, op % 5);
    FUZZ_CHECK(canonical(op, v) == values[i], "symbol {} (kind {}): wrote {}, read {}", i, op % 5, values[i],
               canonical(op, v));
  }
  FUZZ_CHECK(dec.finished_exactly(), "stream of {} bytes not consumed exactly ({} read, overrun {})", bytes.size(),
             dec.position(), dec.overrun());
}

}  // namespace

int entropy(const uint8_t* data, size_t size) {
  Bytes in(data, size);
  switch (in.u8() % 4) {
    case 0:
      gof_payload(in);
      break;
    case 1:
      coefficient_decoders(in);
      break;
    case 2:
      range_decoder(in);
      break;
    default:
      range_round_trip(in);
      break;
  }
  return 0;
}

}  // namespace meshseq::fuzz
