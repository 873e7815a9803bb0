// golden_input KIND FRAMES OUTPUT: writes one small generated animation for
// testdata/make_golden.sh. KIND is "tube" (the embedded sample animation at
// 6 x 5 vertices: a closed ring, two open ends) or "grid" (the test suite's
// folded 6 x 5 grid: a disc). OUTPUT is any writable format; a point cache
// (.pc2, .mdd) keeps no faces, which is how the point-cloud golden file is made.
#include <cstdio>
#include <string>

#include "meshseq/io/formats.h"
#include "meshseq/sample/sample.h"
#include "meshseq/testing/testing.h"

int main(int argc, char** argv) {
  using namespace meshseq;
  if (argc != 4) {
    std::fprintf(stderr, "usage: golden_input tube|grid FRAMES OUTPUT\n");
    return 2;
  }
  const std::string kind = argv[1];
  const auto frames = static_cast<uint32_t>(std::stoul(argv[2]));
  Sequence s;
  if (kind == "tube") {
    s = make_sample_animation({.around = 6, .along = 5, .frames = frames});
  } else if (kind == "grid") {
    s = meshseq::testing::make_wave_sequence(6, 5, frames);
  } else {
    std::fprintf(stderr, "golden_input: unknown kind %s (tube, grid)\n", kind.c_str());
    return 2;
  }
  io::SinkOptions options;
  options.overwrite = true;
  auto source = make_memory_source(s);
  auto sink = io::open_sink(argv[3], s.info, &s.connectivity, options);
  Status status = sink.ok() ? copy_frames(*source, **sink) : sink.status();
  if (!status.ok()) {
    std::fprintf(stderr, "golden_input: %s\n", status.message().c_str());
    return 1;
  }
  return 0;
}
