// Encodes an animation, decodes it GOF by GOF and checks the round trip:
// the decoded frames are bit for bit the encoder's reconstruction, and their
// error is the one the encoder reported, within the KG target.
//
//   roundtrip                  a generated waving flag
//   roundtrip INPUT [MESH]     any animation meshseq reads (.pc2 + MESH.obj, .glb, ...)
#include <meshseq/meshseq.h>
#include <meshseq/version.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

int fail(const std::string& what) {
  std::fprintf(stderr, "roundtrip: %s\n", what.c_str());
  return 1;
}

// A flag of nx x ny vertices waving over `frames` frames.
meshseq::SequenceData make_flag(uint32_t nx, uint32_t ny, uint32_t frames) {
  meshseq::SequenceData s;
  s.info.frame_count = frames;
  s.info.vertex_count = nx * ny;
  s.info.frame_rate = 30.0;
  meshseq::Connectivity c;
  c.vertex_count = nx * ny;
  for (uint32_t j = 0; j + 1 < ny; ++j) {
    for (uint32_t i = 0; i + 1 < nx; ++i) {
      const uint32_t a = j * nx + i, b = a + 1, d = a + nx, e = d + 1;
      c.triangles.push_back({a, b, e});
      c.triangles.push_back({a, e, d});
    }
  }
  s.connectivity = c;
  for (uint32_t t = 0; t < frames; ++t) {
    for (uint32_t j = 0; j < ny; ++j) {
      for (uint32_t i = 0; i < nx; ++i) {
        const float x = static_cast<float>(i) / static_cast<float>(nx - 1);
        const float y = static_cast<float>(j) / static_cast<float>(ny - 1);
        s.positions.push_back(x);
        s.positions.push_back(y);
        s.positions.push_back(0.1f * x * std::sin(6.0f * x + 2.0f * y - 0.2f * static_cast<float>(t)));
      }
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  meshseq::SequenceData input;
  if (argc > 1) {
    meshseq::ReadOptions r;
    if (argc > 2) r.mesh_path = argv[2];
    auto read = meshseq::read_sequence(argv[1], r);
    if (!read.ok()) return fail(read.status().message());
    input = std::move(*read);
  } else {
    input = make_flag(24, 16, 70);
  }
  std::vector<meshseq::Triangle> faces;
  if (input.connectivity) faces = input.connectivity->triangles;

  meshseq::EncodeOptions options;
  options.target_kg = 1.0;
  std::vector<uint8_t> bytes;
  std::vector<float> reconstruction;
  auto encoded = meshseq::encode(input.info, input.positions, faces, options, &bytes, &reconstruction);
  if (!encoded.ok()) return fail(encoded.status().message());

  auto decoder = meshseq::Decoder::open(bytes, {}, "roundtrip.msq");
  if (!decoder.ok()) return fail(decoder.status().message());
  const meshseq::Header& h = decoder->header();
  std::vector<float> decoded;
  for (uint32_t g = 0; g < h.gof_count; ++g) {
    auto frames = decoder->decode_gof(g);
    if (!frames.ok()) return fail(frames.status().message());
    decoded.insert(decoded.end(), frames->begin(), frames->end());
  }
  if (decoded.size() != reconstruction.size() ||
      std::memcmp(decoded.data(), reconstruction.data(), decoded.size() * sizeof(float)) != 0) {
    return fail("the decoded frames differ from the encoder's reconstruction");
  }
  auto error = meshseq::compare(input.info, input.positions, decoded);
  if (!error.ok()) return fail(error.status().message());
  if (error->kg_error_percent != encoded->error.kg_error_percent || error->kg_error_percent > 1.1) {
    return fail("KG error " + std::to_string(error->kg_error_percent) + " %, the encoder reported " +
                std::to_string(encoded->error.kg_error_percent));
  }
  // Damaged bytes are an error with a message, not a crash.
  bytes.resize(bytes.size() / 2);
  auto cut = meshseq::Decoder::open(bytes, {}, "cut.msq");
  if (cut.ok()) {
    bool failed = false;
    for (uint32_t g = 0; g < cut->header().gof_count && !failed; ++g) failed = !cut->decode_gof(g).ok();
    if (!failed) return fail("a truncated file decoded");
  }
  std::printf(
      "roundtrip: meshseq %s: %u frames x %u vertices, %u faces -> %llu bytes (%.3f bpvf), KG %.4f %%, "
      "PSNR %.2f dB, decoded bit for bit\n",
      meshseq::kVersionString, h.frame_count, h.vertex_count, h.face_count,
      static_cast<unsigned long long>(encoded->bytes), encoded->bpvf, error->kg_error_percent, error->psnr_db);
  return 0;
}
