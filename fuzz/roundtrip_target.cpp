// Fuzz target: encode a small sequence made from the input, decode it, and
// check the result against the original.
//
// Input: a parameter block (vertices, frames, faces, encoder options, the
// scale and offset of the coordinates), then int16 coordinates (zero once
// the input ends). Checked:
//   - encoding succeeds (the options are always valid) and is deterministic;
//   - the file decodes, and the decoded frames equal the encoder's
//     reconstruction bit for bit;
//   - every decoded coordinate is within the error bound of the quantizer
//     steps stored in the file (error_bound() below, docs/ROBUSTNESS.md).
#include <algorithm>
#include <cmath>

#include "fuzz_common.h"
#include "fuzz_targets.h"
#include "meshseq/codec/decoder.h"
#include "meshseq/codec/encoder.h"

namespace meshseq::fuzz {
namespace {

using namespace meshseq::codec;

struct Case {
  Sequence sequence;
  EncoderOptions options;
};

Case make_case(Bytes& in) {
  Case c;
  Sequence& s = c.sequence;
  const uint32_t vertices = 1 + in.u8() % 40;
  const uint32_t frames = 1 + in.u8() % 40;
  s.info.vertex_count = vertices;
  s.info.frame_count = frames;
  s.info.frame_rate = in.flag() ? 25.0 : 0.0;
  s.connectivity.vertex_count = vertices;
  switch (in.u8() % 3) {
    case 0:  // no faces (a point cache)
      break;
    case 1:  // a strip
      for (uint32_t i = 0; i + 2 < vertices; ++i) {
        s.connectivity.triangles.push_back(i % 2 ? Triangle{i + 1, i, i + 2} : Triangle{i, i + 1, i + 2});
      }
      break;
    default: {  // any triangles, degenerate and duplicate ones included
      const uint32_t n = in.u8() % 64;
      for (uint32_t f = 0; f < n; ++f) {
        Triangle t;
        for (uint32_t& v : t) v = in.u8() % vertices;
        s.connectivity.triangles.push_back(t);
      }
    }
  }

  EncoderOptions& o = c.options;
  const uint8_t flags = in.u8();
  o.profile = flags & 1 ? Profile::kPaper : Profile::kDefault;
  o.levels = in.u8() % 5;
  const uint32_t gof = in.u8() % 5;
  o.gof = gof == 0 ? 0 : gof << o.levels;  // 0: one GOF
  if (flags & 2) o.clusters = 1 + in.u8() % 8;
  o.compensation = !(flags & 4);
  if (flags & 8) o.lookahead = in.flag() ? LookaheadReference::kFirstFrame : LookaheadReference::kLastFrame;
  if (flags & 16) o.cubic = in.flag();
  if (flags & 32) o.rate_plan = in.flag() ? RatePlan::kSequence : RatePlan::kGof;
  // The trajectory KLT (default profile), windows of the GOF's length.
  const bool klt = (flags & 64) && o.profile == Profile::kDefault;
  o.transform = klt ? TemporalTransform::kKlt : TemporalTransform::kLifting;
  if (klt) o.window = o.gof;
  const uint8_t rate = in.u8();
  if (rate % 4 == 1) {
    o.target_bpvf = 0.05 * std::exp2((rate >> 2) % 11);  // 0.05 .. 51.2
  } else if (rate % 4 == 2) {
    o.target_kg = 0.01 * std::exp2((rate >> 2) % 12);  // 0.01 .. 20.5
  } else {
    o.quality = -29.5 + 0.5 * (in.u8() % 138);  // the whole valid range, (-30, 40)
  }

  // Coordinates: int16 x 2^scale + offset; scales from 2^-40 to 2^40, and
  // sometimes far from the origin.
  const int scale = static_cast<int>(in.u8() % 81) - 40 - 15;
  const uint8_t far = in.u8();
  const float offset = far % 4 == 0 ? std::ldexp(1.0f, far >> 3) * (far & 4 ? -1.0f : 1.0f) : 0.0f;
  s.positions.resize(size_t{vertices} * 3 * frames);
  for (float& x : s.positions) x = std::ldexp(static_cast<float>(static_cast<int16_t>(in.u16())), scale) + offset;
  return c;
}

// The largest coordinate error a GOF may show, per axis, from its steps.
// Every quantized value is within c steps of what it codes: c = 1/2 for the
// paper's rounding, c = 1 for the default profile's DPCM (rounding with a
// dead zone below half a step). An HF frame is its coefficient plus the
// prediction from the frames of coarser levels (open loop), so its error is
// the coefficient's plus at most G times theirs, G = 1 for the two-tap
// prediction and (9 + 9 + 1 + 1) / 16 for the four-tap one. The coarsest
// frames are LF values (of this GOF, or frame 0 from the previous GOF's
// look-ahead).
std::array<double, 3> error_bound(const FileHeader& h, const GofReport& gof, const GofReport* previous) {
  const double c = h.profile == Profile::kPaper ? 0.5 : 1.0;
  const double gain = h.cubic ? 1.25 : 1.0;
  std::array<double, 3> bound{};
  for (size_t a = 0; a < 3; ++a) {
    double e = c * std::max<double>(gof.steps.lf[a], previous ? previous->steps.lf[a] : 0.0);
    for (size_t j = gof.steps.hf.size(); j-- > 0;) e = c * gof.steps.hf[j][a] + gain * e;
    bound[a] = e;
  }
  return bound;
}

}  // namespace

// MESHSEQ_FUZZ_VERBOSE=1 prints each case (for triage).
void describe(const Case& c) {
  if (!std::getenv("MESHSEQ_FUZZ_VERBOSE")) return;
  const Sequence& s = c.sequence;
  const EncoderOptions& o = c.options;
  std::fprintf(stderr,
               "case: %u vertices, %u frames, %zu faces; profile %s, gof %u, levels %u, clusters %d, "
               "compensation %d, lookahead %d, cubic %d, rate plan %d, bpvf %g, kg %g, quality %g\n",
               s.info.vertex_count, s.info.frame_count, s.connectivity.triangles.size(),
               o.profile == Profile::kPaper ? "paper" : "default", o.gof, o.levels,
               o.clusters ? static_cast<int>(*o.clusters) : -1, o.compensation,
               o.lookahead ? static_cast<int>(*o.lookahead) : -1, o.cubic ? static_cast<int>(*o.cubic) : -1,
               static_cast<int>(o.rate_plan), o.target_bpvf.value_or(-1), o.target_kg.value_or(-1), o.quality);
  float lo = INFINITY, hi = -INFINITY;
  for (float x : s.positions) lo = std::min(lo, x), hi = std::max(hi, x);
  std::fprintf(stderr, "      coordinates in [%g, %g]\n", lo, hi);
}

// The first difference between two frames, for the message.
std::string first_difference(const float* a, const float* b, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (std::memcmp(&a[i], &b[i], sizeof(float)) != 0) {
      return fmt::format("vertex {} axis {}: {} vs {}", i / 3, i % 3, a[i], b[i]);
    }
  }
  return "none";
}

int roundtrip(const uint8_t* data, size_t size) {
  Bytes in(data, size);
  const Case c = make_case(in);
  const Sequence& s = c.sequence;
  describe(c);
  FUZZ_CHECK(validate(c.options).ok(), "the target made invalid options");

  std::vector<uint8_t> bytes, again;
  MemorySink recon;
  {
    auto source = make_memory_source(s);
    auto r = encode_memory(*source, &bytes, c.options, &recon);
    FUZZ_CHECK(r.ok(), "encoding failed: {}", r.status().message());
  }
  {
    auto source = make_memory_source(s);
    auto r = encode_memory(*source, &again, c.options);
    FUZZ_CHECK(r.ok() && again == bytes, "encoding is not deterministic");
  }

  auto opened = Decoder::open(bytes, {}, "roundtrip.msq");
  FUZZ_CHECK(opened.ok(), "the encoder's output does not open: {}", opened.status().message());
  Decoder& d = *opened;
  FUZZ_CHECK(d.info().frame_count == s.info.frame_count && d.info().vertex_count == s.info.vertex_count,
             "decoded sequence has other dimensions");
  FUZZ_CHECK(same_faces(*d.connectivity(), s.connectivity), "decoded faces differ");
  auto report = d.report();
  FUZZ_CHECK(report.ok(), "report failed: {}", report.status().message());

  const FileHeader& h = d.impl().file_header();
  const size_t stride = s.info.floats_per_frame();
  FUZZ_CHECK(recon.frames.size() == s.positions.size(), "reconstruction of {} floats", recon.frames.size());
  std::vector<float> xyz(stride);
  double magnitude = 0.0;  // the largest coordinate of the input or the output
  for (float x : s.positions) magnitude = std::max(magnitude, std::fabs(double{x}));
  for (float x : recon.frames) magnitude = std::max(magnitude, std::fabs(double{x}));
  for (uint32_t k = 0; k < s.info.frame_count; ++k) {
    Status st = d.read_frame(k, xyz);
    FUZZ_CHECK(st.ok(), "frame {} does not decode: {}", k, st.message());
    const float* expected = recon.frames.data() + size_t{k} * stride;
    FUZZ_CHECK(std::memcmp(xyz.data(), expected, stride * sizeof(float)) == 0,
               "frame {}: decoder and encoder reconstruction differ: {}", k,
               first_difference(xyz.data(), expected, stride));
    // The KLT keeps no per-coordinate bound (a component it drops moves
    // every vertex by what it held): its decoder agreeing with the encoder
    // is what is checked.
    if (h.transform == TemporalTransform::kKlt) continue;
    const uint32_t g = k / h.gof_size;
    const auto bound = error_bound(h, report->gofs[g], g > 0 ? &report->gofs[g - 1] : nullptr);
    const std::span<const float> original = s.frame(k);
    // Float rounding on top of the bound: dequantization, compensation and
    // the lifting run in float32 on values as large as any in the GOF and its
    // neighbours: a few roundings of 2^-24 of that magnitude per level,
    // carried through the synthesis like the quantization errors.
    const double slack = magnitude * std::exp2(-24) * 8.0 * (h.levels + 2) * std::pow(h.cubic ? 1.25 : 1.0, h.levels);
    for (size_t i = 0; i < stride; ++i) {
      const double err = std::fabs(double{xyz[i]} - double{original[i]});
      FUZZ_CHECK(err <= bound[i % 3] + slack,
                 "frame {} vertex {} axis {}: error {} beyond the bound {} (+{}); original {}, decoded {}", k, i / 3,
                 i % 3, err, bound[i % 3], slack, original[i], xyz[i]);
    }
  }
  return 0;
}

}  // namespace meshseq::fuzz
