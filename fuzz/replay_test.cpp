// Replays every committed fuzz input through its target in the ordinary
// test suite (every build, g++ and the sanitizer build included):
// fuzz/regressions/<target>/ holds the inputs that once crashed a target or
// broke an invariant (each fixed; see docs/ROBUSTNESS.md), fuzz/corpus/<target>/
// the seed and merged corpora. A target aborts on a violated invariant, so a
// failing input kills this test with the target's message and the file name
// printed just before it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "fuzz_targets.h"

namespace meshseq::fuzz {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs_of(const std::string& folder, const std::string& target) {
  std::vector<fs::path> files;
  std::error_code ec;
  const fs::path dir = fs::path(MESHSEQ_FUZZ_DIR) / folder / target;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

size_t replay(const Target& t, const std::string& folder) {
  const std::vector<fs::path> files = inputs_of(folder, t.name);
  for (const fs::path& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::fprintf(stderr, "replaying %s\n", f.c_str());
    t.run(bytes.data(), bytes.size());
  }
  return files.size();
}

class Replay : public ::testing::TestWithParam<Target> {};

TEST_P(Replay, Regressions) { replay(GetParam(), "regressions"); }

TEST_P(Replay, Corpus) {
  const size_t n = replay(GetParam(), "corpus");
  EXPECT_GT(n, 0u) << "no corpus for " << GetParam().name << " (fuzz/make_corpus.sh writes the seeds)";
}

INSTANTIATE_TEST_SUITE_P(Fuzz, Replay, ::testing::ValuesIn(all_targets().begin(), all_targets().end()),
                         [](const ::testing::TestParamInfo<Target>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace meshseq::fuzz
