// The model of the valence symbols of Method::kToumaGotsman (shared by
// encoder and decoder).
//
// A valence is binarized in unary over the valences in order of their usual
// frequency (6, 5, 7, 4, 8, 3, 9); any other (2, 10 and up) escapes to
// Exp-Golomb. Each unary decision is predicted by nine adaptive contexts
// made of the valences around the face (a, x, b) that adds x: a and b, a's
// predecessor p and b's successor n on the active list, and c, the third
// vertex of the conquered face across a -> b; plus whether a or b is a dummy
// (x is then a boundary vertex). Small contexts learn fast, large ones (up
// to p, a, b, n together) capture the regularities of a mesh; a logistic
// mixer (as in PAQ) weighs them per decision, and the mixed probability
// drives the project's range coder. On the four benchmark meshes this saves
// 0.02 (samba) to 0.3 (chicken) bit per vertex over the best single context.
//
// Everything is integer arithmetic, so that encoder and decoder agree
// bit for bit on every platform.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "meshseq/entropy/integer_coder.h"
#include "meshseq/entropy/range_coder.h"

namespace meshseq::connectivity::tg {

namespace logistic {

// 4096 / (1 + exp(-(i - 16) / 2)) for i = 0..32: the logistic function
// sampled every 128 units of the stretch domain (8 fractional bits).
inline constexpr int kSquashPoints[33] = {1,    2,    4,    6,    10,   17,   27,   45,   74,   120,  194,
                                          311,  488,  747,  1102, 1546, 2048, 2550, 2994, 3349, 3608, 3785,
                                          3902, 3976, 4022, 4051, 4069, 4079, 4086, 4090, 4092, 4094, 4095};

// Probability (12 bits) of a log-odds d (8 fractional bits), interpolated.
constexpr int squash(int d) {
  d = std::clamp(d, -2047, 2047);
  const int w = d & 127;
  const int i = (d >> 7) + 16;
  return (kSquashPoints[i] * (128 - w) + kSquashPoints[i + 1] * w + 64) >> 7;
}

// The inverse of squash, tabulated for 12-bit probabilities.
constexpr std::array<int16_t, 4096> make_stretch_table() {
  std::array<int16_t, 4096> t{};
  int next = 0;
  for (int x = -2047; x <= 2047; ++x) {
    const int v = squash(x);
    for (int j = next; j <= v; ++j) t[j] = static_cast<int16_t>(x);
    next = std::max(next, v + 1);
  }
  for (int j = next; j < 4096; ++j) t[j] = 2047;
  return t;
}
inline constexpr std::array<int16_t, 4096> kStretch = make_stretch_table();

// Probability of a 1 (12 bits, 1..4095) held by a BitModel.
inline int p1_of(const entropy::BitModel& m) {
  return std::clamp(static_cast<int>((entropy::kProbOne - m.p0) >> (entropy::kProbBits - 12)), 1, 4095);
}

// Mixes N stretched predictions plus a bias into one probability.
template <int N>
class Mixer {
 public:
  Mixer() { weights_.fill(kInitialWeight); }

  // Returns p(1) in 12 bits, 1..4095; remembers the inputs for update().
  int mix(const std::array<int, N>& stretched) {
    int64_t dot = int64_t{weights_[N]} * kBiasInput;
    for (int i = 0; i < N; ++i) {
      inputs_[i] = stretched[i];
      dot += int64_t{weights_[i]} * stretched[i];
    }
    p1_ = std::clamp(squash(static_cast<int>(std::clamp<int64_t>(dot >> 16, -2047, 2047))), 1, 4095);
    return p1_;
  }
  // Gradient step on the coding cost; the rate is about 1/32.
  void update(int bit) {
    const int err = (bit << 12) - p1_;
    // Clamped so that no stream, however corrupt, can overflow them.
    for (int i = 0; i < N; ++i)
      weights_[i] = std::clamp(weights_[i] + ((inputs_[i] * err) >> 9), -kMaxWeight, kMaxWeight);
    weights_[N] = std::clamp(weights_[N] + ((kBiasInput * err) >> 9), -kMaxWeight, kMaxWeight);
  }

 private:
  static constexpr int32_t kInitialWeight = 19661;  // 0.3 in 16.16
  static constexpr int32_t kMaxWeight = 1 << 24;
  static constexpr int kBiasInput = 77;  // 0.3 in the stretch domain
  std::array<int32_t, N + 1> weights_;
  std::array<int, N> inputs_{};
  int p1_ = 2048;
};

}  // namespace logistic

inline constexpr uint32_t kValenceOrder[] = {6, 5, 7, 4, 8, 3, 9};
inline constexpr int kValenceSteps = 7;

// Valences around the face that adds a vertex (see the top of this file).
struct ValenceNeighbourhood {
  uint32_t a = 6, b = 6, p = 6, n = 6, c = 6;
  bool boundary = false;
};

class ValenceModel {
 public:
  ValenceModel() {
    for (int k = 0; k < kInputs; ++k) tables_[k].resize(kTableSizes[k] * kValenceSteps);
  }

  void encode(entropy::RangeEncoder& enc, const ValenceNeighbourhood& hood, uint32_t valence) {
    select(hood);
    for (int i = 0; i < kValenceSteps; ++i) {
      const int bit = valence != kValenceOrder[i];
      entropy::BitModel mixed = predict(i);
      enc.encode(mixed, bit);
      learn(i, bit);
      if (!bit) return;
    }
    escape_.encode(enc, valence - 2);
  }
  // False when the value overflows or is one the unary steps name.
  bool decode(entropy::RangeDecoder& dec, const ValenceNeighbourhood& hood, uint32_t* valence) {
    select(hood);
    for (int i = 0; i < kValenceSteps; ++i) {
      entropy::BitModel mixed = predict(i);
      const int bit = dec.decode(mixed);
      learn(i, bit);
      if (!bit) {
        *valence = kValenceOrder[i];
        return true;
      }
    }
    uint32_t s = 0;
    if (!escape_.decode(dec, &s) || s > UINT32_MAX - 2) return false;
    *valence = s + 2;
    return *valence < 3 || *valence > 9;
  }

 private:
  static constexpr int kInputs = 9;
  static constexpr size_t kTableSizes[kInputs] = {18, 14, 14, 14, 40, 50, 250, 1250, 250};

  // Context number k of each input, from the neighbourhood.
  void select(const ValenceNeighbourhood& h) {
    auto q5 = [](uint32_t v) { return static_cast<int>(std::clamp<uint32_t>(v, 4, 8) - 4); };
    auto q7 = [](uint32_t v) { return static_cast<int>(std::clamp<uint32_t>(v, 3, 9) - 3); };
    const int bd = h.boundary ? 1 : 0;
    const uint64_t sum = uint64_t{h.a} + h.b;
    const int s9 = static_cast<int>(std::clamp<uint64_t>(sum, 8, 16) - 8);
    const int s4 = static_cast<int>((std::clamp<uint64_t>(sum, 10, 17) - 10) / 2);
    const int pa = q5(h.p), aa = q5(h.a), ba = q5(h.b), na = q5(h.n), ca = q5(h.c);
    const int index[kInputs] = {
        bd * 9 + s9,
        bd * 7 + q7(h.p),
        bd * 7 + q7(h.c),
        bd * 7 + q7(h.n),
        (bd * 5 + pa) * 4 + s4,
        (bd * 5 + aa) * 5 + ba,
        ((bd * 5 + pa) * 5 + aa) * 5 + ba,
        (((bd * 5 + pa) * 5 + aa) * 5 + ba) * 5 + na,
        ((bd * 5 + ca) * 5 + aa) * 5 + ba,
    };
    for (int k = 0; k < kInputs; ++k) selected_[k] = &tables_[k][size_t(index[k]) * kValenceSteps];
  }
  entropy::BitModel predict(int step) {
    std::array<int, kInputs> st;
    for (int k = 0; k < kInputs; ++k) st[k] = logistic::kStretch[logistic::p1_of(selected_[k][step])];
    const int p1 = mixers_[step].mix(st);
    entropy::BitModel m;
    m.p0 = static_cast<uint32_t>(4096 - p1) << (entropy::kProbBits - 12);
    return m;
  }
  void learn(int step, int bit) {
    for (int k = 0; k < kInputs; ++k) selected_[k][step].update(bit);
    mixers_[step].update(bit);
  }

  std::array<std::vector<entropy::BitModel>, kInputs> tables_;
  std::array<entropy::BitModel*, kInputs> selected_{};
  std::array<logistic::Mixer<kInputs>, kValenceSteps> mixers_;
  entropy::UIntModel escape_;
};

}  // namespace meshseq::connectivity::tg
