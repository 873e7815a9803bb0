#include "meshseq/sample/sample.h"

#include <cmath>
#include <numbers>

namespace meshseq {

Sequence make_sample_animation(const SampleOptions& o) {
  Sequence s;
  const uint32_t n = o.around, m = o.along;
  s.info.frame_count = o.frames;
  s.info.vertex_count = n * m;
  s.info.frame_rate = o.frame_rate;
  s.connectivity.vertex_count = n * m;
  for (uint32_t j = 0; j + 1 < m; ++j) {
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t a = j * n + i, b = j * n + (i + 1) % n;
      const uint32_t c = a + n, d = b + n;
      s.connectivity.triangles.push_back({a, b, d});
      s.connectivity.triangles.push_back({a, d, c});
    }
  }
  s.positions.resize(s.info.floats_per_frame() * o.frames);
  const double pi = std::numbers::pi;
  for (uint32_t k = 0; k < o.frames; ++k) {
    const double t = static_cast<double>(k) / o.frame_rate;    // seconds
    const double bend = 0.9 * std::sin(2.0 * pi * 0.4 * t);    // radians over the length
    const double twist = 1.5 * std::sin(2.0 * pi * 0.25 * t);  // radians over the length
    const double drift = 0.15 * t;                             // slow translation
    auto frame = s.frame(k);
    for (uint32_t j = 0; j < m; ++j) {
      const double u = static_cast<double>(j) / (m - 1);  // 0..1 along
      // Radius breathes with a travelling wave.
      const double r = 0.12 * (1.0 + 0.25 * std::sin(2.0 * pi * (2.0 * u - 0.8 * t)));
      // Centre line: an arc of curvature `bend` in the x-z plane, length 1.
      double cx, cz, tx, tz;
      if (std::abs(bend) < 1e-9) {
        cx = 0.0, cz = u, tx = 0.0, tz = 1.0;
      } else {
        const double a = bend * u, rad = 1.0 / bend;
        cx = rad * (1.0 - std::cos(a)), cz = rad * std::sin(a);
        tx = std::sin(a), tz = std::cos(a);
      }
      // Frame normal in the bend plane (n) and binormal y.
      const double nx = tz, nz = -tx;
      for (uint32_t i = 0; i < n; ++i) {
        const double phi = 2.0 * pi * i / n + twist * u;
        const double px = r * std::cos(phi), py = r * std::sin(phi);
        const size_t v = size_t{j} * n + i;
        frame[3 * v + 0] = static_cast<float>(cx + px * nx + drift);
        frame[3 * v + 1] = static_cast<float>(py);
        frame[3 * v + 2] = static_cast<float>(cz + px * nz);
      }
    }
  }
  return s;
}

}  // namespace meshseq
