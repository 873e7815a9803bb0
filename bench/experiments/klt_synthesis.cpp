// The inverse KLT a decoder would run (issue 17 research, not the codec):
// frame t of a window, x(t, v, a) = sum_k B[a n + t][k] c_k(v), in float,
// each sum in increasing k (no reassociation: the same result with SSE2,
// AVX2 or WASM SIMD, as the project's strict IEEE flags demand), vectorised
// across vertices, over tiles of vertices whose coefficients stay in cache.
// For counting instructions per vertex-frame under callgrind, not for timing:
//   valgrind --tool=callgrind klt_synthesis N V K
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

constexpr size_t kBlock = 16;  // vertices per block: 4 SSE2 (2 AVX) accumulators

// b: 3n x K (row a n + t), c: K x V, out: n frames of 3V floats. Each row
// of b against a block of 16 vertices' coefficients (K cache lines, in L1
// across the rows), the 16 sums in registers.
void synthesize(const float* b, const float* c, size_t n, size_t v_count, size_t k_count, float* out) {
  for (size_t v0 = 0; v0 < v_count; v0 += kBlock) {
    const size_t m = std::min(kBlock, v_count - v0);
    for (size_t r = 0; r < 3 * n; ++r) {
      const float* row = b + r * k_count;
      float acc[kBlock] = {};
      if (m == kBlock) {
        for (size_t k = 0; k < k_count; ++k) {
          const float w = row[k];
          const float* ck = c + k * v_count + v0;
          for (size_t i = 0; i < kBlock; ++i) acc[i] += w * ck[i];
        }
      } else {
        for (size_t k = 0; k < k_count; ++k) {
          for (size_t i = 0; i < m; ++i) acc[i] += row[k] * c[k * v_count + v0 + i];
        }
      }
      const size_t t = r % n, a = r / n;
      float* f = out + t * 3 * v_count + 3 * v0 + a;
      for (size_t i = 0; i < m; ++i) f[3 * i] = acc[i];
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: klt_synthesis FRAMES VERTICES COMPONENTS\n");
    return 2;
  }
  const size_t n = std::strtoul(argv[1], nullptr, 10), v = std::strtoul(argv[2], nullptr, 10),
               k = std::strtoul(argv[3], nullptr, 10);
  std::vector<float> b(3 * n * k), c(k * v), out(3 * n * v);
  for (size_t i = 0; i < b.size(); ++i) b[i] = static_cast<float>(i % 7) * 0.01f;
  for (size_t i = 0; i < c.size(); ++i) c[i] = static_cast<float>(i % 11) * 0.1f;
  synthesize(b.data(), c.data(), n, v, k, out.data());
  // FNV-1a of the output's bits: equal for every build that computes the same floats.
  uint64_t hash = 14695981039346656037ull;
  for (float x : out) {
    uint32_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    hash = (hash ^ bits) * 1099511628211ull;
  }
  std::printf("%zu frames x %zu vertices, K %zu: hash %016llx\n", n, v, k, static_cast<unsigned long long>(hash));
  return 0;
}
