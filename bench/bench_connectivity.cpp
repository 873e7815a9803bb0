// Connectivity coding on the real meshes of ../shared/data: bits per vertex
// of the Touma-Gotsman symbols and of the vertex permutation, next to the
// interim index-delta coder, and the share of the whole file at 2 bpvf.
// Then Google Benchmark timings of TG encode and decode.
//
//   build/bench/bench_connectivity [--data DIR] [--table-only] [google benchmark flags]
//
// DIR defaults to $MESHSEQ_DATA_DIR, else ../shared/data. --table-only
// prints the tables (the ones in docs/CONNECTIVITY.md) and stops.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/connectivity/tg_coder.h"

namespace {

using meshseq::Connectivity;
namespace conn = meshseq::connectivity;

const char* const kMeshes[] = {"chicken", "cow", "horse-gallop", "samba"};

// Private face-list loader (the OBJ reader lives in io/): counts `v` lines
// and reads 1-based `f` lines; polygons are fanned.
bool load_face_list(const std::string& path, Connectivity* c) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) == 0) {
      ++c->vertex_count;
    } else if (line.rfind("f ", 0) == 0) {
      std::istringstream s(line.substr(2));
      std::vector<uint32_t> idx;
      std::string tok;
      while (s >> tok) idx.push_back(static_cast<uint32_t>(std::stoul(tok)) - 1);
      for (size_t k = 2; k < idx.size(); ++k) c->triangles.push_back({idx[0], idx[k - 1], idx[k]});
    }
  }
  return meshseq::validate_connectivity(*c).ok();
}

// numSamples of a PC2 header (int32 at offset 28), 0 if unreadable.
uint32_t pc2_frames(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char header[32];
  if (!in.read(header, 32) || std::memcmp(header, "POINTCACHE2", 11) != 0) return 0;
  int32_t n;
  std::memcpy(&n, header + 28, 4);
  return n > 0 ? static_cast<uint32_t>(n) : 0;
}

struct Mesh {
  std::string name;
  Connectivity c;
  uint32_t frames = 0;
};

std::vector<Mesh>& meshes() {
  static std::vector<Mesh> all;
  return all;
}

// The fastest of `repeat` runs (the machine is shared: the minimum is the
// least disturbed measurement).
double seconds_of(auto&& f, int repeat) {
  double best = 1e30;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

int print_table() {
  std::printf(
      "| mesh | V | F | TG symbols: bytes / bits per vertex | permutation: bytes / bits per vertex "
      "| TG total bytes | interim (index delta) bytes | share of the file at 2 bpvf: TG / interim "
      "| TG encode / decode ms |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  std::string details;
  for (const Mesh& m : meshes()) {
    conn::TgStats st;
    auto tg = conn::encode_touma_gotsman(m.c, true, &st);
    auto interim = conn::encode(m.c, {conn::Method::kIndexDelta});
    if (!tg.ok() || !interim.ok()) {
      std::fprintf(stderr, "%s: encode failed\n", m.name.c_str());
      return 1;
    }
    auto dec = conn::decode(tg->bytes, m.c.vertex_count);
    if (!dec.ok()) {
      std::fprintf(stderr, "%s: decode failed: %s\n", m.name.c_str(), dec.status().message().c_str());
      return 1;
    }
    const double v = m.c.vertex_count;
    const double enc_s = seconds_of([&] { (void)conn::encode_touma_gotsman(m.c, true); }, 20);
    const double dec_s = seconds_of([&] { (void)conn::decode(tg->bytes, m.c.vertex_count); }, 20);
    // 2 bits per vertex per frame over the whole sequence.
    const double file_bytes = 2.0 * v * m.frames / 8.0;
    std::printf("| %s | %u | %zu | %zu / %.3f | %zu / %.3f | %zu | %zu | %.2f%% / %.2f%% | %.2f / %.2f |\n",
                m.name.c_str(), m.c.vertex_count, m.c.triangles.size(), tg->symbol_bytes, 8.0 * tg->symbol_bytes / v,
                tg->permutation_bytes, 8.0 * tg->permutation_bytes / v, tg->bytes.size(), interim->bytes.size(),
                100.0 * tg->bytes.size() / file_bytes, 100.0 * interim->bytes.size() / file_bytes, 1e3 * enc_s,
                1e3 * dec_s);
    char line[512];
    std::snprintf(line, sizeof line, "| %s | %zu | %zu | %zu | %zu | %zu | %zu | %zu | %zu | %.3f |\n", m.name.c_str(),
                  st.components, st.adds, st.splits, st.merges, st.dummy_vertices, st.copied_vertices,
                  st.isolated_vertices, st.extra_faces,
                  static_cast<double>(st.walk_steps) / static_cast<double>(m.c.triangles.size()));
    details += line;
  }
  std::printf(
      "\nTG symbols include the method byte and the header. Share = connectivity bytes / (2 x V x "
      "frames / 8). Times: fastest of 20 runs, keep_vertex_order on.\n\n");
  std::printf(
      "| mesh | components | adds | splits | merges | dummy vertices | vertex copies | isolated "
      "vertices | extra faces | list walk steps per face |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | "
      "---: | ---: | ---: |\n%s\n",
      details.c_str());
  return 0;
}

void BM_Encode(benchmark::State& state, const Mesh* m) {
  for (auto _ : state) benchmark::DoNotOptimize(conn::encode_touma_gotsman(m->c, true));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * m->c.vertex_count));
}

void BM_Decode(benchmark::State& state, const Mesh* m) {
  auto enc = conn::encode_touma_gotsman(m->c, true);
  for (auto _ : state) benchmark::DoNotOptimize(conn::decode(enc->bytes, m->c.vertex_count));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * m->c.vertex_count));
}

}  // namespace

int main(int argc, char** argv) {
  const char* env = std::getenv("MESHSEQ_DATA_DIR");
  std::string dir = env && *env ? env : "../shared/data";
  std::vector<char*> rest{argv[0]};
  bool table_only = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--data") == 0 && i + 1 < argc) {
      dir = argv[++i];
    } else if (std::strcmp(argv[i], "--table-only") == 0) {
      table_only = true;
    } else {
      rest.push_back(argv[i]);
    }
  }
  for (const char* name : kMeshes) {
    Mesh m;
    m.name = name;
    const std::string base = dir + "/" + name + "/" + name;
    if (!load_face_list(base + ".obj", &m.c)) {
      std::fprintf(stderr, "skipping %s: %s.obj not found or invalid\n", name, base.c_str());
      continue;
    }
    m.frames = pc2_frames(base + ".pc2");
    meshes().push_back(std::move(m));
  }
  if (meshes().empty()) {
    std::fprintf(stderr, "no meshes found under %s (use --data DIR)\n", dir.c_str());
    return 1;
  }
  if (int rc = print_table(); rc != 0 || table_only) return rc;
  for (const Mesh& m : meshes()) {
    benchmark::RegisterBenchmark(("TgEncode/" + m.name).c_str(), BM_Encode, &m);
    benchmark::RegisterBenchmark(("TgDecode/" + m.name).c_str(), BM_Decode, &m);
  }
  int bargc = static_cast<int>(rest.size());
  benchmark::Initialize(&bargc, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
