// Fuzz target: the .msq decoder as a whole (the public Decoder).
#include <cmath>
#include <memory>

#include "fuzz_common.h"
#include "fuzz_targets.h"
#include "meshseq/codec/format/container.h"
#include "meshseq/core/crc32.h"
#include "meshseq/core/sequence.h"
#include "meshseq/meshseq.h"

namespace meshseq::fuzz {
namespace {

// The documented limits scaled down, so that -malloc_limit_mb (scripts/fuzz.sh)
// catches any allocation that is not bounded by them or by the input size.
DecodeOptions fuzz_limits() {
  DecodeOptions l;
  l.max_vertices = 1u << 12;
  l.max_frames = 1u << 16;
  l.max_gof_bytes = uint64_t{16} << 20;
  return l;
}

// Vertex-frames decoded per input at most (keeps every execution short; the
// frames beyond are covered by inputs with fewer vertices).
constexpr uint64_t kMaxVertexFrames = uint64_t{1} << 20;

// The input with the CRC of every chunk recomputed (walking the chunks from
// the preamble while their lengths fit).
std::vector<uint8_t> with_fixed_crcs(std::span<const uint8_t> in) {
  std::vector<uint8_t> out(in.begin(), in.end());
  size_t at = codec::kPreambleBytes;
  while (at + codec::kChunkOverhead <= out.size()) {
    uint32_t length = 0;
    std::memcpy(&length, &out[at + 1], 4);
    if (length > out.size() - at - codec::kChunkOverhead) break;
    const uint32_t crc = crc32(std::span<const uint8_t>(out).subspan(at, 5 + size_t{length}));
    std::memcpy(&out[at + 5 + length], &crc, 4);
    at += codec::kChunkOverhead + length;
  }
  return out;
}

using Frames = std::vector<std::vector<float>>;

// Opens the bytes and decodes frames in `order`; a frame that fails stays
// empty. Checks what the decoder promises about what it returns.
StatusOr<Frames> decode(std::span<const uint8_t> bytes, const std::vector<uint32_t>* order) {
  auto opened = Decoder::open(bytes, fuzz_limits(), "fuzz.msq");
  if (!opened.ok()) return opened.status();
  Decoder& d = *opened;
  const SequenceInfo& info = d.info();
  const Header& h = d.header();
  FUZZ_CHECK(info.frame_count == h.frame_count && info.vertex_count == h.vertex_count, "info differs from the header");
  FUZZ_CHECK(info.frame_count >= 1 && info.vertex_count >= 1, "empty sequence accepted");
  FUZZ_CHECK(info.vertex_count <= fuzz_limits().max_vertices, "vertex limit not enforced");
  const Connectivity* c = d.connectivity();
  FUZZ_CHECK(c && c->vertex_count == info.vertex_count && c->triangles.size() == h.face_count,
             "connectivity does not match the header");
  FUZZ_CHECK(validate_connectivity(*c).ok(), "connectivity with an index out of range");

  auto report = d.report();
  if (report.ok()) {
    FUZZ_CHECK(report->gofs.size() == h.gof_count, "report lists {} GOFs of {}", report->gofs.size(), h.gof_count);
    for (const auto& g : report->gofs) {
      for (float s : g.steps.lf) FUZZ_CHECK(std::isfinite(s) && s > 0, "LF step {}", s);
      FUZZ_CHECK(g.steps.hf.size() == h.levels, "HF steps of {} levels", g.steps.hf.size());
    }
  } else {
    check_failure(report.status());
  }

  Frames frames(info.frame_count);
  if (!order) return frames;
  uint64_t budget = kMaxVertexFrames;
  for (uint32_t k : *order) {
    if (budget < info.vertex_count) break;
    budget -= info.vertex_count;
    std::vector<float> xyz(info.floats_per_frame());
    Status s = d.read_frame(k, xyz);
    if (!s.ok()) {
      check_failure(s);
      FUZZ_CHECK(s.code() != StatusCode::kInvalidArgument, "valid frame request refused: {}", s.message());
      continue;
    }
    for (size_t i = 0; i < xyz.size(); ++i) {
      FUZZ_CHECK(std::isfinite(xyz[i]), "frame {}: coordinate {} is {}", k, i, xyz[i]);
    }
    frames[k] = std::move(xyz);
  }
  return frames;
}

void decode_both_ways(std::span<const uint8_t> bytes) {
  auto probe = decode(bytes, nullptr);
  if (!probe.ok()) {
    check_failure(probe.status());
    return;
  }
  const uint32_t n = static_cast<uint32_t>(probe->size());
  // In order, then seeking: the last frame first, then backwards GOF by GOF
  // (each jump decodes the chunks the GOF depends on).
  std::vector<uint32_t> forward(n), seeking;
  for (uint32_t k = 0; k < n; ++k) forward[k] = k;
  for (uint32_t k = n; k-- > 0;) seeking.push_back(k);
  auto a = decode(bytes, &forward);
  auto b = decode(bytes, &seeking);
  FUZZ_CHECK(a.ok() && b.ok(), "a file that opened once failed to open again");
  for (uint32_t k = 0; k < n; ++k) {
    const auto& x = (*a)[k];
    const auto& y = (*b)[k];
    if (x.empty() || y.empty()) continue;
    FUZZ_CHECK(std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0,
               "frame {} decodes differently in order and when seeking", k);
  }
}

}  // namespace

int msq_decoder(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> bytes(data, size);
  decode_both_ways(bytes);
  const std::vector<uint8_t> fixed = with_fixed_crcs(bytes);
  if (!std::equal(fixed.begin(), fixed.end(), bytes.begin())) decode_both_ways(fixed);
  return 0;
}

}  // namespace meshseq::fuzz
