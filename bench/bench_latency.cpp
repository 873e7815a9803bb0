// What a player waits for: the time from opening a .msq file to its first
// decoded frame, and from asking for a frame elsewhere in the file (a seek
// from where the reader is) to having it. Through the public API, as a
// player would use it (one Decoder, read_frame()).
//
//   bench_latency [--runs N] [--seeks S] FILE.msq...
//
// For each file: "open" (the header, the connectivity and the coding graph),
// "first frame" (open and frame 0), and over S seeks to frames spread over
// the file in a shuffled order, each from the frame read before, the median
// and the largest. Each figure is the median over N runs (default 5) on a
// fresh Decoder. Prints a Markdown table row per file, in milliseconds.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "meshseq/meshseq.h"

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "bench_latency: %s\n", what.c_str());
  std::exit(1);
}

struct Figures {
  uint32_t frames = 0;
  double open = 0, first = 0, seek_median = 0, seek_max = 0;
};

Figures measure_once(const std::string& path, uint32_t seeks) {
  Figures f;
  const auto t0 = Clock::now();
  auto decoder = meshseq::Decoder::open_file(path);
  if (!decoder.ok()) fail(decoder.status().message());
  f.open = ms_since(t0);
  const meshseq::SequenceInfo& info = decoder->info();
  f.frames = info.frame_count;
  std::vector<float> frame(info.floats_per_frame());
  if (auto s = decoder->read_frame(0, frame); !s.ok()) fail(s.message());
  f.first = ms_since(t0);
  // Frames spread over the file (the middle of each of `seeks` equal
  // parts), visited in a fixed shuffled order.
  std::vector<uint32_t> targets;
  for (uint32_t i = 0; i < seeks; ++i) {
    targets.push_back(static_cast<uint32_t>((uint64_t{2} * i + 1) * info.frame_count / (2 * uint64_t{seeks})));
  }
  std::shuffle(targets.begin(), targets.end(), std::mt19937(1));
  std::vector<double> times;
  for (uint32_t k : targets) {
    const auto t = Clock::now();
    if (auto s = decoder->read_frame(k, frame); !s.ok()) fail(s.message());
    times.push_back(ms_since(t));
  }
  f.seek_median = median(times);
  f.seek_max = times.empty() ? 0.0 : *std::max_element(times.begin(), times.end());
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  uint32_t seeks = 16;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--seeks" && i + 1 < argc) {
      seeks = static_cast<uint32_t>(std::max(1, std::atoi(argv[++i])));
    } else if (!a.empty() && a[0] == '-') {
      fail("unknown option " + a + " (bench_latency [--runs N] [--seeks S] FILE.msq...)");
    } else {
      files.push_back(a);
    }
  }
  if (files.empty()) fail("no file (bench_latency [--runs N] [--seeks S] FILE.msq...)");
  std::printf("| file | frames | open ms | first frame ms | seek ms, median | seek ms, largest |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: |\n");
  for (const std::string& path : files) {
    std::vector<double> open, first, seek_median, seek_max;
    uint32_t frames = 0;
    for (int r = 0; r < runs; ++r) {
      const Figures f = measure_once(path, seeks);
      open.push_back(f.open);
      first.push_back(f.first);
      seek_median.push_back(f.seek_median);
      seek_max.push_back(f.seek_max);
      frames = f.frames;
    }
    const size_t slash = path.find_last_of('/');
    std::printf("| %s | %u | %.2f | %.2f | %.2f | %.2f |\n",
                path.substr(slash == std::string::npos ? 0 : slash + 1).c_str(), frames, median(open), median(first),
                median(seek_median), median(seek_max));
  }
  return 0;
}
