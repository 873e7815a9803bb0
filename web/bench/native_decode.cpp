// Native decode throughput, measured as web/bench/node_decode.mjs measures the
// WASM decoder: the file in memory, Decoder::open then decode_gof for every
// GOF, one untimed warm-up run, the fastest of RUNS runs, printed as JSON.
//   build/web/msq_decode_bench FILE.msq [RUNS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "meshseq/core/file.h"
#include "meshseq/meshseq.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: msq_decode_bench FILE.msq [RUNS]\n");
    return 2;
  }
  const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  auto bytes = meshseq::read_file(argv[1]);
  if (!bytes.ok()) {
    std::fprintf(stderr, "msq_decode_bench: %s\n", bytes.status().message().c_str());
    return 1;
  }
  double best = 1e300, cold = 0;
  uint32_t frames = 0, vertices = 0;
  for (int i = 0; i <= runs; ++i) {
    const auto start = std::chrono::steady_clock::now();
    auto d = meshseq::Decoder::open(*bytes, {}, argv[1]);
    if (!d.ok()) {
      std::fprintf(stderr, "msq_decode_bench: %s\n", d.status().message().c_str());
      return 1;
    }
    for (uint32_t g = 0; g < d->header().gof_count; ++g) {
      auto frames_of_gof = d->decode_gof(g);
      if (!frames_of_gof.ok()) {
        std::fprintf(stderr, "msq_decode_bench: %s\n", frames_of_gof.status().message().c_str());
        return 1;
      }
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    frames = d->header().frame_count;
    vertices = d->header().vertex_count;
    if (i > 0) best = std::min(best, s);  // run 0 warms up
    if (i == 0) cold = s;                 // what a fresh process pays: first touches of memory included
  }
  std::printf(
      "{\"engine\":\"native\",\"file\":\"%s\",\"runs\":%d,\"seconds\":%.6f,\"frames_per_second\":%."
      "1f,"
      "\"mvertices_per_second\":%.3f,\"cold_seconds\":%.6f}\n",
      argv[1], runs, best, frames / best, double(frames) * vertices / best / 1e6, cold);
  return 0;
}
