// Writes the seed corpora of the fuzz targets (fuzz/make_corpus.sh runs it):
// small synthetic sequences and meshes, encoded and written in every format,
// plus inputs in each target's own parameter layout (fuzz_targets.h). Output:
// <out>/<target>/seed-<what>. Deterministic: the same files on every run.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "meshseq/basis/gltf_basis.h"
#include "meshseq/codec/decoder.h"
#include "meshseq/codec/encoder.h"
#include "meshseq/codec/paper_coefficient_coder.h"
#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/core/file.h"
#include "meshseq/io/formats.h"
#include "meshseq/io/obj.h"

namespace fs = std::filesystem;
using namespace meshseq;

namespace {

fs::path g_out;
int g_files = 0;

void put(const std::string& target, const std::string& name, std::span<const uint8_t> bytes) {
  const fs::path dir = g_out / target;
  fs::create_directories(dir);
  std::ofstream f(dir / ("seed-" + name), std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  ++g_files;
}
void put(const std::string& target, const std::string& name, std::string_view text) {
  put(target, name, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "make_corpus: %s\n", what.c_str());
  std::exit(1);
}
template <typename T>
T must(StatusOr<T> v, const char* what) {
  if (!v.ok()) die(fmt::format("{}: {}", what, v.status().message()));
  return std::move(v).value();
}
void must(const Status& s, const char* what) {
  if (!s.ok()) die(fmt::format("{}: {}", what, s.message()));
}

// A small deterministic LCG (no <random> distributions: their output differs
// between standard libraries).
struct Lcg {
  uint64_t state;
  uint32_t next() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<uint32_t>(state >> 33);
  }
};

// An nx x ny grid folded into a moving surface.
Sequence wave(uint32_t nx, uint32_t ny, uint32_t frames, bool faces = true) {
  Sequence s;
  s.info.frame_count = frames;
  s.info.vertex_count = nx * ny;
  s.info.frame_rate = 25.0;
  s.connectivity.vertex_count = nx * ny;
  if (faces) {
    for (uint32_t j = 0; j + 1 < ny; ++j) {
      for (uint32_t i = 0; i + 1 < nx; ++i) {
        const uint32_t a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
        s.connectivity.triangles.push_back({a, b, d});
        s.connectivity.triangles.push_back({a, d, c});
      }
    }
  }
  s.positions.resize(s.info.floats_per_frame() * frames);
  for (uint32_t k = 0; k < frames; ++k) {
    const double t = 0.1 * k;
    for (uint32_t v = 0; v < nx * ny; ++v) {
      const double x = double(v % nx) / nx, y = double(v / nx) / ny;
      float* p = &s.positions[(size_t{k} * nx * ny + v) * 3];
      p[0] = static_cast<float>(x + 0.2 * t);
      p[1] = static_cast<float>(y + 0.05 * std::sin(3 * x + t));
      p[2] = static_cast<float>(0.1 * std::sin(4 * x - 2 * t) * std::cos(3 * y + t));
    }
  }
  return s;
}

std::vector<uint8_t> encode(const Sequence& s, const codec::EncoderOptions& o) {
  std::vector<uint8_t> bytes;
  auto source = make_memory_source(s);
  must(codec::encode_memory(*source, &bytes, o), "encode");
  return bytes;
}

// The chunks of a .msq file: (type, payload).
std::vector<std::pair<char, std::vector<uint8_t>>> chunks(std::span<const uint8_t> file) {
  std::vector<std::pair<char, std::vector<uint8_t>>> out;
  size_t at = codec::kPreambleBytes;
  while (at + codec::kChunkOverhead <= file.size()) {
    uint32_t length = 0;
    std::memcpy(&length, &file[at + 1], 4);
    out.push_back(
        {static_cast<char>(file[at]), std::vector<uint8_t>(file.begin() + at + 5, file.begin() + at + 5 + length)});
    at += codec::kChunkOverhead + length;
    if (out.back().first == 'I') break;
  }
  return out;
}

// entropy mode 0 inputs (entropy_target.cpp, gof_payload()) for every GOF
// chunk of a file.
void entropy_seeds(const std::string& name, std::span<const uint8_t> file) {
  auto d = must(Decoder::open(file, {}, name), "open");
  const codec::FileHeader& h = d.impl().file_header();
  const Connectivity& c = *d.connectivity();
  if (h.vertex_count > 48 || c.triangles.size() > 63 || h.levels > 4) die(name + ": too big for entropy seeds");
  const uint32_t gof =
      h.gof_size < h.frame_count ? h.gof_size : ((h.gof_size + (1u << h.levels) - 1) >> h.levels) << h.levels;
  if ((gof >> h.levels) > 4 || h.frame_count > 8 * gof) die(name + ": GOF layout not expressible");
  const codec::CodingGraph& graph = d.impl().coding_graph();
  std::vector<uint8_t> labels;
  uint32_t g = 0;
  for (const auto& [type, payload] : chunks(file)) {
    if (type != 'G') continue;
    std::vector<uint8_t> in;
    in.push_back(0);  // mode
    in.push_back(static_cast<uint8_t>(h.vertex_count - 1));
    in.push_back(h.levels);
    in.push_back(static_cast<uint8_t>((gof >> h.levels) - 1));
    in.push_back(static_cast<uint8_t>((h.frame_count - 1) & 0xFF));
    in.push_back(static_cast<uint8_t>((h.frame_count - 1) >> 8));
    in.push_back(static_cast<uint8_t>(h.clusters - 1));
    const bool give_labels = !labels.empty();
    in.push_back(static_cast<uint8_t>((h.profile == Profile::kPaper ? 1 : 0) | (h.compensation ? 2 : 0) |
                                      (h.lookahead_reference << 2) | (h.cubic ? 8 : 0) | (give_labels ? 16 : 0) |
                                      (g > 0 ? 32 : 0)));
    in.push_back(static_cast<uint8_t>(g));
    in.push_back(3);  // DecodeDepth::kAll
    in.push_back(static_cast<uint8_t>(c.triangles.size()));
    for (const Triangle& t : c.triangles) {
      for (uint32_t v : t) in.push_back(static_cast<uint8_t>(v));
    }
    if (give_labels) in.insert(in.end(), labels.begin(), labels.end());
    if (g > 0) {
      std::vector<float> frame0(size_t{h.vertex_count} * 3);
      must(d.read_frame(g * h.gof_size, frame0), "frame 0");
      const auto* p = reinterpret_cast<const uint8_t*>(frame0.data());
      in.insert(in.end(), p, p + frame0.size() * 4);
    }
    in.insert(in.end(), payload.begin(), payload.end());
    put("entropy", fmt::format("gof-{}-{}", name, g), in);
    auto p = must(codec::decode_gof_payload(payload, h, g, labels, graph, {}, codec::DecodeDepth::kLabels), "labels");
    if (p.cluster_mode == codec::ClusterMode::kNew) labels = p.labels;
    if (p.cluster_mode == codec::ClusterMode::kSingle) labels.clear();
    ++g;
  }
}

void msq_seeds() {
  struct Variant {
    const char* name;
    Sequence s;
    codec::EncoderOptions o;
  };
  std::vector<Variant> variants;
  auto add = [&](const char* name, Sequence s, auto tweak) {
    codec::EncoderOptions o;
    o.transform = TemporalTransform::kLifting;  // the KLT's seeds say so
    tweak(o);
    variants.push_back({name, std::move(s), o});
  };
  add("klt", wave(4, 3, 9), [](codec::EncoderOptions& o) { o.transform = TemporalTransform::kKlt; });
  add("klt-windows", wave(4, 3, 10), [](codec::EncoderOptions& o) {
    o.transform = TemporalTransform::kKlt;
    o.window = 3;
    o.target_kg = 0.5;
  });
  add("default", wave(4, 3, 9), [](codec::EncoderOptions& o) {
    o.gof = 4;
    o.levels = 2;
  });
  add("paper", wave(4, 3, 9), [](codec::EncoderOptions& o) {
    o.profile = Profile::kPaper;
    o.gof = 4;
    o.levels = 2;
  });
  add("clusters", wave(4, 3, 10), [](codec::EncoderOptions& o) {
    o.gof = 4;
    o.levels = 1;
    o.clusters = 3;
  });
  add("paper-clusters-first", wave(4, 3, 9), [](codec::EncoderOptions& o) {
    o.profile = Profile::kPaper;
    o.gof = 2;
    o.levels = 1;
    o.clusters = 4;
    o.lookahead = codec::LookaheadReference::kFirstFrame;
  });
  add("one-gof", wave(3, 3, 7), [](codec::EncoderOptions& o) {
    o.gof = 0;
    o.levels = 3;
  });
  add("one-frame", wave(3, 2, 1), [](codec::EncoderOptions& o) { o.levels = 0; });
  add("no-faces", wave(5, 2, 6, false), [](codec::EncoderOptions& o) {
    o.gof = 2;
    o.levels = 1;
  });
  add("no-compensation", wave(4, 2, 8), [](codec::EncoderOptions& o) {
    o.gof = 8;
    o.levels = 3;
    o.compensation = false;
  });
  add("index-delta", wave(3, 3, 5), [](codec::EncoderOptions& o) {
    o.gof = 4;
    o.levels = 2;
    o.connectivity_method = connectivity::Method::kIndexDelta;
  });
  add("bpvf", wave(4, 3, 12), [](codec::EncoderOptions& o) {
    o.gof = 4;
    o.levels = 2;
    o.target_bpvf = 40.0;
  });
  add("kg-paper", wave(4, 3, 12), [](codec::EncoderOptions& o) {
    o.profile = Profile::kPaper;
    o.gof = 4;
    o.levels = 2;
    o.target_kg = 1.0;
  });
  add("two-tap", wave(4, 4, 9), [](codec::EncoderOptions& o) {
    o.gof = 8;
    o.levels = 3;
    o.cubic = false;
    o.quality = 6;
  });
  for (const Variant& v : variants) {
    const std::vector<uint8_t> bytes = encode(v.s, v.o);
    put("msq_decoder", v.name, bytes);
    // The entropy target decodes lifting GOF payloads only.
    if (v.o.transform != TemporalTransform::kKlt) entropy_seeds(v.name, bytes);
  }
}

void entropy_direct_seeds() {
  // Mode 1: an HF level of 5 vertices, 8 frames, 3 levels (decode_hf_level).
  {
    const uint32_t vertices = 5, frames = 8;
    const codec::GofLayout layout = codec::make_gof_layout(frames, 3, true);
    std::vector<int32_t> q((frames + 1) * vertices * 3);
    for (size_t i = 0; i < q.size(); ++i) q[i] = static_cast<int32_t>(i % 7) - 3;
    std::vector<uint32_t> order = {0, 1, 2, 3, 4};
    std::vector<uint8_t> in = {1, 4, 3, 1, 0, 0, 0, 0, 0};
    // vertices, levels, lookahead (frames = (1 + 0) << 3), cubic off, which = hf, identity order, level 1
    const auto s = codec::encode_hf_level(q, vertices * 3, layout.hf[0], order);
    in.insert(in.end(), s.begin(), s.end());
    put("entropy", "hf-level", in);
  }
  // Modes 2 and 3: symbol programs over every kind.
  Lcg rng{7};
  for (int k = 0; k < 6; ++k) {
    std::vector<uint8_t> in = {static_cast<uint8_t>(2 + k % 2), 9};
    for (int i = 0; i < 10; ++i) in.push_back(static_cast<uint8_t>(rng.next()));
    for (int i = 0; i < 64 + 40 * k; ++i) in.push_back(static_cast<uint8_t>(rng.next() >> (k % 8)));
    put("entropy", fmt::format("symbols-{}", k), in);
  }
}

Connectivity tetrahedron() { return {4, {{0, 1, 2}, {0, 3, 1}, {1, 3, 2}, {2, 3, 0}}}; }

void connectivity_seeds() {
  struct Mesh {
    const char* name;
    Connectivity c;
  };
  std::vector<Mesh> meshes;
  meshes.push_back({"tetrahedron", tetrahedron()});
  meshes.push_back({"grid", wave(5, 4, 1).connectivity});
  Connectivity fin = wave(4, 3, 1).connectivity;
  fin.vertex_count += 1;
  fin.triangles.push_back({1, 5, 12});  // a third face on edge (1, 5)
  fin.triangles.push_back({2, 2, 3});   // degenerate
  fin.triangles.push_back({0, 1, 5});   // duplicate
  meshes.push_back({"fin", fin});
  Connectivity bowtie = tetrahedron();
  for (Triangle t : tetrahedron().triangles) {
    for (uint32_t& v : t) v = v == 0 ? 0 : v + 4;
    bowtie.triangles.push_back(t);
  }
  bowtie.vertex_count = 8;  // two tetrahedra sharing vertex 0; vertex 4 in no face
  meshes.push_back({"bowtie", bowtie});
  Lcg rng{11};
  Connectivity soup{20, {}};
  for (int f = 0; f < 15; ++f) soup.triangles.push_back({rng.next() % 20, rng.next() % 20, rng.next() % 20});
  meshes.push_back({"soup", soup});
  // A 6 x 4 torus (closed, genus 1).
  Connectivity torus{24, {}};
  for (uint32_t j = 0; j < 4; ++j) {
    for (uint32_t i = 0; i < 6; ++i) {
      const uint32_t a = j * 6 + i, b = j * 6 + (i + 1) % 6, c = ((j + 1) % 4) * 6 + i,
                     d = ((j + 1) % 4) * 6 + (i + 1) % 6;
      torus.triangles.push_back({a, b, d});
      torus.triangles.push_back({a, d, c});
    }
  }
  meshes.push_back({"torus", torus});
  meshes.push_back({"empty", Connectivity{3, {}}});
  for (const Mesh& m : meshes) {
    for (auto method : {connectivity::Method::kToumaGotsman, connectivity::Method::kIndexDelta}) {
      for (bool keep : {true, false}) {
        if (method == connectivity::Method::kIndexDelta && !keep) continue;
        connectivity::EncodeOptions o;
        o.method = method;
        o.keep_vertex_order = keep;
        const auto e = must(connectivity::encode(m.c, o), "connectivity");
        std::vector<uint8_t> in = {static_cast<uint8_t>(m.c.vertex_count & 0xFF),
                                   static_cast<uint8_t>(m.c.vertex_count >> 8)};
        in.insert(in.end(), e.bytes.begin(), e.bytes.end());
        put("connectivity",
            fmt::format("{}-{}{}", m.name, method == connectivity::Method::kIndexDelta ? "delta" : "tg",
                        keep ? "" : "-reordered"),
            in);
      }
    }
  }
}

// Writes `s` through io's sink for `name` in a scratch folder; returns the bytes.
std::vector<uint8_t> written_as(const fs::path& scratch, const std::string& name, const Sequence& s) {
  const std::string path = (scratch / name).string();
  auto sink = must(io::open_sink(path, s.info, &s.connectivity, {.overwrite = true}), "sink");
  auto source = make_memory_source(s);
  must(copy_frames(*source, *sink), "write");
  return must(read_file(path), "read back");
}

std::string base64(std::span<const uint8_t> b) {
  static const char* kDigits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < b.size(); i += 3) {
    const uint32_t v =
        uint32_t{b[i]} << 16 | (i + 1 < b.size() ? uint32_t{b[i + 1]} << 8 : 0) | (i + 2 < b.size() ? b[i + 2] : 0);
    out += kDigits[v >> 18];
    out += kDigits[(v >> 12) & 63];
    out += i + 1 < b.size() ? kDigits[(v >> 6) & 63] : '=';
    out += i + 2 < b.size() ? kDigits[v & 63] : '=';
  }
  return out;
}

// A glTF written by hand: a triangle, one sparse morph target, CUBICSPLINE
// weights over two keys, the buffer as a data URI.
std::string sparse_cubic_gltf() {
  std::vector<float> floats = {0, 0, 0, 1, 0, 0, 0, 1, 0};  // positions (36 bytes)
  std::vector<uint8_t> buffer(reinterpret_cast<uint8_t*>(floats.data()),
                              reinterpret_cast<uint8_t*>(floats.data()) + 36);
  auto append = [&](const void* p, size_t n) {
    buffer.insert(buffer.end(), static_cast<const uint8_t*>(p), static_cast<const uint8_t*>(p) + n);
  };
  const uint32_t sparse_index = 1;
  append(&sparse_index, 4);  // offset 36
  const float sparse_value[3] = {0, 0, 1};
  append(sparse_value, 12);  // offset 40
  const float times[2] = {0, 1};
  append(times, 8);                             // offset 52
  const float weights[6] = {0, 0, 0, 0, 1, 0};  // in, value, out per key
  append(weights, 24);                          // offset 60, 84 bytes in all
  return fmt::format(
      R"({{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}],)"
      R"("bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":4}},)"
      R"({{"buffer":0,"byteOffset":40,"byteLength":12}},{{"buffer":0,"byteOffset":52,"byteLength":8}},)"
      R"({{"buffer":0,"byteOffset":60,"byteLength":24}}],)"
      R"("accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},)"
      R"({{"componentType":5126,"count":3,"type":"VEC3","sparse":{{"count":1,"indices":{{"bufferView":1,"componentType":5125}},)"
      R"("values":{{"bufferView":2}}}}}},{{"bufferView":3,"componentType":5126,"count":2,"type":"SCALAR","min":[0],"max":[1]}},)"
      R"({{"bufferView":4,"componentType":5126,"count":6,"type":"SCALAR"}}],)"
      R"("meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"targets":[{{"POSITION":1}}]}}]}}],)"
      R"("nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],)"
      R"("animations":[{{"samplers":[{{"input":2,"output":4,"interpolation":"CUBICSPLINE"}}],)"
      R"("channels":[{{"sampler":0,"target":{{"node":0,"path":"weights"}}}}]}}]}})",
      buffer.size(), base64(buffer));
}

// glTF basis files (meshseq encode -o X.glb): each --gltf-compression mode,
// .glb and .gltf, several frame ranges with normals, so that the reader's
// KHR_mesh_quantization, EXT_meshopt_compression (its three codecs and the
// EXPONENTIAL filter), node visibility and frame grid are reached.
void basis_seeds() {
  const Sequence s = wave(5, 4, 12);
  struct Seed {
    const char* name;
    io::GltfCompression compression;
    bool binary, normals;
    uint32_t range_frames;
  };
  const Seed seeds[] = {
      {"basis-meshopt-glb", io::GltfCompression::kMeshopt, true, false, 512},
      {"basis-meshopt-gltf", io::GltfCompression::kMeshopt, false, false, 512},
      {"basis-quantize-glb", io::GltfCompression::kQuantize, true, false, 512},
      {"basis-none-gltf", io::GltfCompression::kNone, false, false, 512},
      {"basis-meshopt-ranges-normals-glb", io::GltfCompression::kMeshopt, true, true, 16},
  };
  Sequence longer = wave(5, 4, 40);
  for (const Seed& seed : seeds) {
    basis::GltfBasisOptions o;
    o.compression = seed.compression;
    o.normals = seed.normals;
    o.max_range_frames = seed.range_frames;
    o.target_kg = 1.0;
    auto src = make_memory_source(seed.range_frames < 512 ? longer : s);
    std::vector<uint8_t> bytes;
    must(basis::encode_gltf_basis(*src, seed.binary, o, &bytes).take_status(), seed.name);
    put("gltf_reader", seed.name, bytes);
  }
}

void reader_seeds() {
  const fs::path scratch = fs::temp_directory_path() / fmt::format("meshseq-corpus-{}", ::getpid());
  fs::create_directories(scratch);
  const Sequence small = wave(3, 2, 4), one = wave(2, 2, 1);
  for (const auto& [name, s] : {std::pair<std::string, const Sequence&>{"small", small}, {"one-frame", one}}) {
    put("pc2_reader", name, written_as(scratch, "a.pc2", s));
    const std::vector<uint8_t> mdd = written_as(scratch, "a.mdd", s);
    put("mdd_reader", name, mdd);
    put("gltf_reader", name + "-glb", written_as(scratch, "a.glb", s));
    put("gltf_reader", name + "-gltf", written_as(scratch, "a.gltf", s));
    if (name == "small") {
      // Blender's layout: one extra rest-pose block before the frames.
      std::vector<uint8_t> blender(mdd.begin(), mdd.begin() + 8 + 4 * s.info.frame_count);
      blender.insert(blender.end(), mdd.end() - 12 * s.info.vertex_count, mdd.end());
      blender.insert(blender.end(), mdd.begin() + 8 + 4 * s.info.frame_count, mdd.end());
      put("mdd_reader", "blender", blender);
    }
  }
  fs::remove_all(scratch);
  std::string obj;
  io::append_obj_text(small.frame(0), small.connectivity, "a grid", &obj);
  put("obj_reader", "grid", obj);
  put("obj_reader", "forms",
      "\xEF\xBB\xBF# every face form\nmtllib a.mtl\no thing\nv 0 0 0\nv 1 0 0 1\nv 1 1 0 0.5 0.5 0.5\nv 0 1 0\n"
      "v 1e-40 -0.0 +2.5e3\nvt 0 0\nvn 0 0 1\ng group\ns off\nusemtl m\n"
      "f 1/1/1 2/1/1 3/1/1\nf 1//1 3//1 4//1\nf -5 -4 -1\nf 1/1 2/1 3/1 4/1 5/1\nl 1 2\np 3\n\r\n");
  put("gltf_reader", "sparse-cubic", sparse_cubic_gltf());
  basis_seeds();
}

void roundtrip_seeds() {
  Lcg rng{3};
  for (int k = 0; k < 24; ++k) {
    std::vector<uint8_t> in;
    // vertices, frames, frame rate, faces: a mix of every parameter.
    const int n = 40 + 30 * (k % 8);
    for (int i = 0; i < n; ++i) in.push_back(static_cast<uint8_t>(rng.next()));
    // Smooth coordinates after the parameters (the encoder's usual input).
    for (int i = 0; i < 600; ++i) {
      const int16_t v = static_cast<int16_t>(8000 * std::sin(0.05 * i + k) + (rng.next() % 64));
      in.push_back(static_cast<uint8_t>(v & 0xFF));
      in.push_back(static_cast<uint8_t>(static_cast<uint16_t>(v) >> 8));
    }
    put("roundtrip", fmt::format("mix-{}", k), in);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_FOLDER\n", argv[0]);
    return 2;
  }
  g_out = argv[1];
  msq_seeds();
  entropy_direct_seeds();
  connectivity_seeds();
  reader_seeds();
  roundtrip_seeds();
  std::printf("make_corpus: %d seed files in %s\n", g_files, g_out.c_str());
  return 0;
}
