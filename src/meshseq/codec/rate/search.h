// The one-dimensional search the rate control shares: the bit allocation's
// multiplier for a GOF's target (allocation.h), the multiplier that meets
// the sequence's target on the plan and the first GOF's calibration point
// (rate_controller.h). Each searches a quantity monotone in its variable.
#pragma once

#include <cmath>

namespace meshseq::codec {

// Where a probe fell: inside the target (kInside), inside and close enough
// to stop (kDone), or outside.
enum class Probe { kInside, kDone, kOutside };

// Bisection between `inside` (within the target) and `outside` (not): at
// most `iterations` halvings, while the two are more than `tolerance` apart.
// `probe(x)` classifies x. Returns the last point found inside (`inside` if
// none).
template <typename ProbeFn>
double bisect(double inside, double outside, int iterations, double tolerance, ProbeFn&& probe) {
  for (int i = 0; i < iterations && std::abs(outside - inside) > tolerance; ++i) {
    const double mid = 0.5 * (inside + outside);
    const Probe p = probe(mid);
    if (p == Probe::kOutside) {
      outside = mid;
      continue;
    }
    inside = mid;
    if (p == Probe::kDone) break;
  }
  return inside;
}

}  // namespace meshseq::codec
