// The glTF basis coder's driver: frame ranges, the rate control over Delta,
// the file read back for the error a viewer sees (gltf_basis.h).
#include "meshseq/basis/gltf_basis.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "meshseq/basis/basis_internal.h"
#include "meshseq/core/file.h"

namespace meshseq::basis {

namespace {

using internal::RangeBuild;
using internal::RangeModel;

// The .msq encoder's final tolerances (acceptable() for the last GOF).
constexpr double kKgTolerance = 0.03;
constexpr double kBpvfTolerance = 0.01;
// Bisection on log2(Delta / diagonal) within these bounds, to this width.
constexpr double kMinLogStep = -40.0, kMaxLogStep = 4.0, kLogStepPrecision = 1e-4;
constexpr int kMaxBisections = 48;
// Rounds of the KG target corrected by the error measured on the file.
constexpr int kMaxKgRounds = 5;
// Range splits when a range wants more targets than allowed; ranges are not
// split below this many frames.
constexpr int kMaxSplitRounds = 6;
constexpr uint32_t kMinRangeFrames = 8;

struct Built {
  std::vector<uint8_t> bytes;
  double distortion = 0.0;  // estimated squared error
  std::vector<RangeBuild> ranges;
  double delta = 0.0;
};

class Coder {
 public:
  Coder(const Sequence& s, bool binary, const GltfBasisOptions& o) : s_(s), binary_(binary), o_(o) {
    const size_t n = s.info.floats_per_frame();
    for (uint32_t t = 0; t < s.info.frame_count; ++t) {
      const std::span<const float> f = s.frame(t);
      double mean[3] = {0, 0, 0};
      for (size_t i = 0; i < n; ++i) mean[i % 3] += f[i];
      for (double& m : mean) m /= s.info.vertex_count;
      for (size_t i = 0; i < n; ++i) spread_ += (f[i] - mean[i % 3]) * (f[i] - mean[i % 3]);
    }
    double lo[3], hi[3];
    for (int c = 0; c < 3; ++c) lo[c] = hi[c] = s.frame(0)[c];
    for (size_t i = 0; i < n; ++i) {
      lo[i % 3] = std::min<double>(lo[i % 3], s.frame(0)[i]);
      hi[i % 3] = std::max<double>(hi[i % 3], s.frame(0)[i]);
    }
    diagonal_ = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                          (hi[2] - lo[2]) * (hi[2] - lo[2]));
    if (!(diagonal_ > 0.0)) diagonal_ = 1.0;
  }

  StatusOr<GltfBasisResult> run(std::vector<uint8_t>* out) {
    const auto start = std::chrono::steady_clock::now();
    split_evenly();
    StatusOr<Built> built = Built{};
    for (int round = 0;; ++round) {
      built = rate_control();
      if (!built.ok()) return built.status();
      if (round == kMaxSplitRounds) break;
      // Split the ranges that want more targets, where that lowers D + lambda R
      // at the step found.
      std::vector<RangeModel> unsplit = models_;
      if (!split_where_wanted(*built)) break;
      MESHSEQ_ASSIGN_OR_RETURN(Built split, build(built->delta));
      const double lambda = internal::kLambdaPerStep2 * built->delta * built->delta;
      if (split.distortion + lambda * 8.0 * double(split.bytes.size()) >=
          built->distortion + lambda * 8.0 * double(built->bytes.size())) {
        models_ = std::move(unsplit);
        break;
      }
    }
    GltfBasisResult r;
    MESHSEQ_ASSIGN_OR_RETURN(r.error, measure(built->bytes));
    r.bytes = built->bytes.size();
    r.frames = s_.info.frame_count;
    r.vertices = s_.info.vertex_count;
    r.step = built->delta;
    r.attempts = attempts_;
    for (const RangeBuild& b : built->ranges) r.ranges.push_back(b.report);
    *out = std::move(built->bytes);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }

 private:
  // Ranges of at most max_range_frames, of equal lengths.
  void split_evenly() {
    const uint32_t f = s_.info.frame_count;
    const uint32_t count = (f + o_.max_range_frames - 1) / o_.max_range_frames;
    std::vector<uint32_t> firsts;
    for (uint32_t r = 0; r < count; ++r) firsts.push_back(static_cast<uint32_t>(uint64_t{f} * r / count));
    remodel(firsts);
  }

  // The PCA of every range starting at `firsts`, reusing those unchanged.
  void remodel(const std::vector<uint32_t>& firsts) {
    const uint32_t f = s_.info.frame_count;
    std::vector<RangeModel> models;
    for (size_t r = 0; r < firsts.size(); ++r) {
      const uint32_t first = firsts[r], end = r + 1 < firsts.size() ? firsts[r + 1] : f;
      const uint32_t span = end - first + (end < f ? 1 : 0);  // and the next range's first frame
      auto same = std::find_if(models_.begin(), models_.end(),
                               [&](const RangeModel& m) { return m.first == first && m.shown == end - first; });
      if (same != models_.end()) {
        models.push_back(std::move(*same));
      } else {
        models.push_back(internal::model_range(s_, first, end - first, span, o_.max_targets + 1, o_));
      }
    }
    models_ = std::move(models);
  }

  // Splits the ranges that want more targets than allowed; false if none.
  bool split_where_wanted(const Built& b) {
    std::vector<uint32_t> firsts;
    bool split = false;
    for (size_t r = 0; r < models_.size(); ++r) {
      firsts.push_back(models_[r].first);
      if (b.ranges[r].wants_more && models_[r].shown >= 2 * kMinRangeFrames) {
        firsts.push_back(models_[r].first + models_[r].shown / 2);
        split = true;
      }
    }
    if (split) remodel(firsts);
    return split;
  }

  StatusOr<Built> build(double delta) {
    ++attempts_;
    Built b;
    b.delta = delta;
    io::MorphAsset asset;
    asset.frame_count = s_.info.frame_count;
    asset.vertex_count = s_.info.vertex_count;
    asset.frame_rate = s_.info.frame_rate > 0.0 ? s_.info.frame_rate : 25.0;
    asset.connectivity = &s_.connectivity;
    asset.compression = o_.compression;
    asset.normals = o_.normals;
    for (size_t i = 0; i < models_.size(); ++i) {
      const RangeModel& m = models_[i];
      RangeBuild r = internal::build_range(m, delta, o_, fixed_k_.empty() ? std::nullopt : std::optional(fixed_k_[i]));
      b.distortion += r.distortion;
      b.ranges.push_back(std::move(r));
    }
    for (RangeBuild& r : b.ranges) asset.ranges.push_back(std::move(r.range));
    MESHSEQ_ASSIGN_OR_RETURN(b.bytes, io::write_morph_asset(asset, binary_));
    return b;
  }

  double kg_estimate(const Built& b) const { return spread_ > 0 ? 100.0 * std::sqrt(b.distortion / spread_) : 0.0; }
  double bpvf_of(const Built& b) const {
    return 8.0 * static_cast<double>(b.bytes.size()) / (double(s_.info.vertex_count) * s_.info.frame_count);
  }

  // The Delta closest to where `fits` (the error or the rate at most the
  // target) stops holding, by bisection on log2 Delta: the largest fitting
  // one when fits holds below it (an error), the smallest when it holds
  // above (a rate).
  template <typename Fits>
  StatusOr<Built> boundary(Fits fits, bool fits_below) {
    double lo = kMinLogStep, hi = kMaxLogStep;
    std::optional<Built> best;
    for (int i = 0; i < kMaxBisections && hi - lo > kLogStepPrecision; ++i) {
      const double mid = (lo + hi) / 2;
      MESHSEQ_ASSIGN_OR_RETURN(Built b, build(diagonal_ * std::exp2(mid)));
      const bool ok = fits(b);
      if (ok == fits_below) {
        lo = mid;
      } else {
        hi = mid;
      }
      if (ok) best = std::move(b);
    }
    if (best) return std::move(*best);
    // Nothing fits: the nearest end.
    return build(diagonal_ * std::exp2(fits_below ? kMinLogStep : kMaxLogStep));
  }

  // The rate control. K follows Delta (D + lambda R), so the files of one
  // search lie on the convex hull of the rate-distortion points, which jumps
  // where K does: a target that falls into such a jump (few components,
  // each removing much error) is reached by a second search with every
  // range's K frozen at the first result's, where the steps alone move.
  StatusOr<Built> rate_control() {
    if (!o_.target_bpvf && !o_.target_kg) return build(diagonal_ * std::exp2(-o_.quality));
    MESHSEQ_ASSIGN_OR_RETURN(Built b, o_.target_bpvf ? rate_search() : kg_search());
    if (!o_.target_bpvf && miss_ <= kKgTolerance) return b;
    if (o_.target_bpvf && bpvf_of(b) >= *o_.target_bpvf * (1 - kBpvfTolerance)) return b;
    // A rate within the jump: the frozen K of the first result with finer
    // steps, or one component more per range with coarser ones; an error
    // within the jump: that K with coarser steps.
    const double first_miss = miss_;
    std::optional<Built> best;
    for (size_t more : o_.target_bpvf ? std::vector<size_t>{1, 0} : std::vector<size_t>{0}) {
      fixed_k_.clear();
      for (const RangeBuild& r : b.ranges) fixed_k_.push_back(r.k + more);
      StatusOr<Built> refined = o_.target_bpvf ? rate_search() : kg_search();
      fixed_k_.clear();
      if (!refined.ok()) return refined.status();
      const bool better = o_.target_bpvf ? bpvf_of(*refined) <= *o_.target_bpvf &&
                                               refined->distortion < (best ? best->distortion : b.distortion)
                                         : miss_ < first_miss;
      if (better) best = std::move(*refined);
    }
    if (!best) miss_ = first_miss;
    return best ? std::move(*best) : std::move(b);
  }

  StatusOr<Built> rate_search() {
    const double target = *o_.target_bpvf;
    return boundary([&](const Built& b) { return bpvf_of(b) <= target; }, false);
  }

  // The estimate of the error, corrected by the error of the file read back;
  // sets miss_, the relative miss of the file returned.
  StatusOr<Built> kg_search() {
    const double target = *o_.target_kg;
    double aim = target;
    std::optional<Built> best;
    miss_ = INFINITY;
    for (int round = 0; round < kMaxKgRounds; ++round) {
      MESHSEQ_ASSIGN_OR_RETURN(Built b, boundary([&](const Built& x) { return kg_estimate(x) <= aim; }, true));
      MESHSEQ_ASSIGN_OR_RETURN(ErrorMetrics e, measure(b.bytes));
      const double kg = e.kg_error_percent;
      const double miss = std::fabs(kg - target) / target;
      if (miss < miss_ && (kg <= target * (1 + kKgTolerance) || !best)) {
        miss_ = miss;
        best = std::move(b);
      }
      if (miss <= kKgTolerance || !(kg > 0.0)) break;
      aim *= target / kg;
    }
    return std::move(*best);
  }

  // The error of what a viewer shows: the file read back by the reader.
  StatusOr<ErrorMetrics> measure(const std::vector<uint8_t>& bytes) {
    MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<FrameSource> test,
                             io::open_gltf_bytes(bytes, binary_, binary_ ? "output.glb" : "output.gltf"));
    std::unique_ptr<FrameSource> reference = make_memory_source(s_);
    return compare_sequences(*reference, *test);
  }

  const Sequence& s_;
  bool binary_;
  GltfBasisOptions o_;
  double spread_ = 0.0;
  double diagonal_ = 1.0;
  std::vector<RangeModel> models_;
  std::vector<size_t> fixed_k_;  // per range, during the second search
  double miss_ = 0.0;            // of the last kg_search()
  uint32_t attempts_ = 0;
};

}  // namespace

Status validate_options(const GltfBasisOptions& o) {
  if (!(o.quality > -30 && o.quality < 40)) return InvalidArgument("--quality {} is out of range", o.quality);
  if (o.target_bpvf && o.target_kg) return InvalidArgument("--bpvf and --kg cannot be combined");
  if (o.target_bpvf && !(*o.target_bpvf > 0 && *o.target_bpvf < 1000)) {
    return InvalidArgument("--bpvf {} is out of range", *o.target_bpvf);
  }
  if (o.target_kg && !(*o.target_kg > 0 && *o.target_kg < 100)) {
    return InvalidArgument("--kg {} is out of range", *o.target_kg);
  }
  if (o.max_targets < 1 || o.max_targets > 256) return InvalidArgument("max_targets {} (1..256)", o.max_targets);
  if (o.max_range_frames < 2 * kMinRangeFrames) {
    return InvalidArgument("max_range_frames {} (at least {})", o.max_range_frames, 2 * kMinRangeFrames);
  }
  return {};
}

StatusOr<GltfBasisResult> encode_gltf_basis(FrameSource& source, bool binary, const GltfBasisOptions& options,
                                            std::vector<uint8_t>* out) {
  MESHSEQ_RETURN_IF_ERROR(validate_options(options));
  const Connectivity* c = source.connectivity();
  if (!c || c->triangles.empty()) {
    return InvalidArgument("glTF output needs faces: give the connectivity with --mesh");
  }
  return no_throw("glTF basis encoder", [&]() -> StatusOr<GltfBasisResult> {
    MESHSEQ_ASSIGN_OR_RETURN(Sequence s, read_all(source));
    Coder coder(s, binary, options);
    return coder.run(out);
  });
}

StatusOr<GltfBasisResult> encode_gltf_basis_file(FrameSource& source, const std::string& path, bool overwrite,
                                                 const GltfBasisOptions& options) {
  std::string ext = path.size() >= 5 ? path.substr(path.size() - 5) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  const bool binary = ext != ".gltf";
  MESHSEQ_ASSIGN_OR_RETURN(AtomicOutput output, AtomicOutput::create(path, overwrite));
  std::vector<uint8_t> bytes;
  StatusOr<GltfBasisResult> r = encode_gltf_basis(source, binary, options, &bytes);
  if (!r.ok()) return std::move(r).take_status().context(path);
  MESHSEQ_RETURN_IF_ERROR(output.write(bytes));
  MESHSEQ_RETURN_IF_ERROR(output.commit());
  return r;
}

}  // namespace meshseq::basis
