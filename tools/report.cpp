#include "report.h"

#include <fmt/format.h>

#include <cstdio>

#include "meshseq/core/file.h"

namespace meshseq::cli {

const char* profile_name(Profile p) { return p == Profile::kPaper ? "paper" : "default"; }
const char* transform_name(TemporalTransform t) { return t == TemporalTransform::kKlt ? "klt" : "lifting"; }

void print_encode_summary(const std::string& output, const EncodeResult& r) {
  const double raw = 12.0 * r.header.vertex_count * r.header.frame_count;
  std::printf("%s: %llu bytes, %.3f bpvf, %.1fx smaller than float32, %.2f s, KG error %.4f %%\n", output.c_str(),
              static_cast<unsigned long long>(r.bytes), r.bpvf, raw / static_cast<double>(r.bytes), r.seconds,
              r.error.kg_error_percent);
}

nlohmann::json bits_json(const PartBits& b) {
  nlohmann::json j;
  j["header"] = b.header;
  j["connectivity"] = b.connectivity;
  j["permutation"] = b.permutation;
  j["compensation"] = b.compensation;
  j["lf"] = b.lf;
  j["model"] = b.model;
  j["basis"] = b.basis;
  j["coefficients"] = b.coefficients;
  uint64_t hf = 0;
  for (uint64_t x : b.hf) hf += x;
  j["hf"] = hf;
  j["hf_levels"] = b.hf;
  j["total"] = b.total();
  return j;
}

nlohmann::json encode_report_json(const EncodeResult& r, const EncodeOptions& o) {
  nlohmann::json j;
  j["frames"] = r.header.frame_count;
  j["vertices"] = r.header.vertex_count;
  j["faces"] = r.header.face_count;
  j["bytes"] = r.bytes;
  j["bpvf"] = r.bpvf;
  j["kg_error_percent"] = r.error.kg_error_percent;
  j["max_abs_error"] = r.error.max_abs_error;
  j["rmse"] = r.error.rmse;
  j["psnr_db"] = r.error.psnr_db;
  j["encode_seconds"] = r.seconds;
  j["bits"] = bits_json(r.report.parts);
  j["profile"] = profile_name(o.profile);
  j["transform"] = transform_name(r.header.transform);
  j["gof"] = r.header.gof_size;
  j["levels"] = r.header.levels;
  j["clusters"] = r.header.clusters;
  j["compensation"] = r.header.compensation;
  j["rate_control"] = o.target_bpvf ? "bpvf" : o.target_kg ? "kg" : "quality";
  if (o.target_bpvf) j["target_bpvf"] = *o.target_bpvf;
  if (o.target_kg) j["target_kg_percent"] = *o.target_kg;
  j["quality"] = o.quality;
  j["attempts"] = r.attempts;
  add_subbands_json(subband_table(r.report, r.header.levels, false), j);
  return j;
}

nlohmann::json msq_report_json(const Header& h, uint64_t bytes, const BitReport& r) {
  nlohmann::json j;
  j["format"] = "msq";
  j["version"] = h.format_version;
  j["frames"] = h.frame_count;
  j["vertices"] = h.vertex_count;
  j["faces"] = h.face_count;
  j["bytes"] = bytes;
  j["bpvf"] = 8.0 * static_cast<double>(bytes) / (static_cast<double>(h.vertex_count) * h.frame_count);
  j["raw_bytes"] = 12ull * h.vertex_count * h.frame_count;
  j["frame_rate"] = h.frame_rate;
  j["profile"] = profile_name(h.profile);
  j["transform"] = transform_name(h.transform);
  j["gof"] = h.gof_size;
  j["levels"] = h.levels;
  j["clusters"] = h.clusters;
  j["compensation"] = h.compensation;
  j["bits"] = bits_json(r.parts);
  nlohmann::json gofs = nlohmann::json::array();
  for (const auto& g : r.gofs) {
    nlohmann::json x;
    x["first_frame"] = g.first_frame;
    x["frames"] = g.frames;
    x["bytes"] = g.bytes;
    x["lf_step"] = g.steps.lf;
    x["hf_steps"] = g.steps.hf;
    if (h.transform == TemporalTransform::kKlt) {
      x["components"] = g.components;
      x["basis_bytes"] = g.basis_bytes;
      x["coefficient_bytes"] = g.coefficient_bytes;
    }
    gofs.push_back(x);
  }
  j["gofs"] = gofs;
  return j;
}

void print_msq_report(const std::string& path, const Header& h, uint64_t bytes, const BitReport& r) {
  const double vf = static_cast<double>(h.vertex_count) * h.frame_count;
  std::printf("%s: meshseq file, format version %u\n", path.c_str(), h.format_version);
  std::printf("  frames %u, vertices %u, faces %u", h.frame_count, h.vertex_count, h.face_count);
  if (h.frame_rate > 0) std::printf(", %.3g fps", h.frame_rate);
  std::printf("\n  %llu bytes, %.3f bpvf (raw float32: %llu bytes)\n", static_cast<unsigned long long>(bytes),
              8.0 * static_cast<double>(bytes) / vf,
              static_cast<unsigned long long>(12ull * h.vertex_count * h.frame_count));
  if (h.transform == TemporalTransform::kKlt) {
    std::printf("  profile %s, trajectory KLT in windows of %u frames\n", profile_name(h.profile), h.gof_size);
  } else {
    std::printf("  profile %s, lifting, GOF %u, %u levels, %s\n", profile_name(h.profile), h.gof_size, h.levels,
                h.compensation ? fmt::format("compensation with {} clusters", h.clusters).c_str() : "no compensation");
  }
  auto line = [&](const char* name, uint64_t bits) {
    std::printf("  %-14s %12llu bits %8.4f bpvf %6.2f %%\n", name, static_cast<unsigned long long>(bits),
                static_cast<double>(bits) / vf, 100.0 * static_cast<double>(bits) / static_cast<double>(8 * bytes));
  };
  const PartBits& b = r.parts;
  line("header", b.header);
  line("connectivity", b.connectivity);
  line("permutation", b.permutation);
  line("compensation", b.compensation);
  line("LF", b.lf);
  for (size_t j = 0; j < b.hf.size(); ++j) line(fmt::format("HF level {}", j + 1).c_str(), b.hf[j]);
  if (b.basis) line("KLT basis", b.basis);
  if (b.coefficients) line("coefficients", b.coefficients);
  if (b.model) line("model", b.model);
  for (size_t g = 0; g < r.gofs.size() && h.transform == TemporalTransform::kKlt; ++g) {
    std::printf("  window %zu: frames %u..%u, %u components\n", g, r.gofs[g].first_frame,
                r.gofs[g].first_frame + r.gofs[g].frames - 1, r.gofs[g].components);
  }
}

namespace {

std::string band_name(uint32_t level) { return level == 0 ? std::string("LF") : fmt::format("HF{}", level); }
constexpr const char* kAxes[3] = {"x", "y", "z"};

float step_of(const GofSteps& s, uint32_t level, uint32_t axis) {
  return level == 0 ? s.lf[axis] : s.hf[level - 1][axis];
}

// Actual bits of GOF g's stream of `level` (0 = LF).
uint64_t actual_bits(const GofReport& g, uint32_t level) {
  return 8 * (level == 0 ? g.lf_bytes : g.hf_bytes[level - 1]);
}

}  // namespace

SubbandTable subband_table(const BitReport& r, uint32_t levels, bool from_file) {
  SubbandTable t;
  t.levels = levels;
  t.report = &r;
  if (from_file) {
    t.model_source = r.model.empty() ? "not in the file (encode with --bpvf or --kg and --keep-model to keep it)"
                                     : "the encoder's allocation (the file's 'M' chunk)";
  } else {
    t.model_source =
        r.model.empty() ? "none: one uniform step for every subband (--quality), no model" : "the encoder's allocation";
  }
  return t;
}

void add_subbands_json(const SubbandTable& t, nlohmann::json& j) {
  const size_t per_gof = 3 + 3 * size_t{t.levels};
  const BitReport& r = *t.report;
  const bool modelled = !r.model.empty();
  nlohmann::json subbands = nlohmann::json::array(), streams = nlohmann::json::array();
  double predicted_total = 0;
  uint64_t actual_total = 0;
  for (size_t g = 0; g < r.gofs.size(); ++g) {
    for (uint32_t level = 0; level <= t.levels; ++level) {
      double predicted = 0;
      for (uint32_t axis = 0; axis < 3; ++axis) {
        nlohmann::json x;
        x["gof"] = g;
        x["level"] = level;
        x["band"] = band_name(level);
        x["axis"] = kAxes[axis];
        x["step"] = step_of(r.gofs[g].steps, level, axis);
        const size_t b = g * per_gof + (level == 0 ? axis : 3 + 3 * (level - 1) + axis);
        if (modelled && b < r.model.size()) {
          const SubbandReport& m = r.model[b];
          x["sigma"] = m.sigma;
          x["shape"] = m.shape;
          x["rate_sigma"] = r.model_rate_fits ? nlohmann::json(m.rate_sigma) : nlohmann::json(nullptr);
          x["rate_shape"] = r.model_rate_fits ? nlohmann::json(m.rate_shape) : nlohmann::json(nullptr);
          x["predicted_bits"] = m.predicted_bits;
          x["correction"] = m.correction;
          predicted += m.predicted_bits;
        } else {
          for (const char* k : {"sigma", "shape", "rate_sigma", "rate_shape", "predicted_bits", "correction"}) {
            x[k] = nullptr;
          }
        }
        subbands.push_back(x);
      }
      nlohmann::json st;
      st["gof"] = g;
      st["level"] = level;
      st["band"] = band_name(level);
      st["actual_bits"] = actual_bits(r.gofs[g], level);
      st["predicted_bits"] = modelled ? nlohmann::json(predicted) : nlohmann::json(nullptr);
      streams.push_back(st);
      predicted_total += predicted;
      actual_total += actual_bits(r.gofs[g], level);
    }
  }
  j["model"] = t.model_source;
  j["subbands"] = subbands;
  j["streams"] = streams;
  j["predicted_bits_total"] = modelled ? nlohmann::json(predicted_total) : nlohmann::json(nullptr);
  j["actual_stream_bits_total"] = actual_total;
}

void print_subband_table(const SubbandTable& t) {
  const size_t per_gof = 3 + 3 * size_t{t.levels};
  const BitReport& r = *t.report;
  const bool modelled = !r.model.empty();
  std::printf("  subbands, model: %s\n", t.model_source.c_str());
  std::printf("  (x y z of a band are coded in one stream: actual bits per stream, on its xyz line)\n");
  std::printf("  %4s %-4s %-4s %10s %10s %5s", "GOF", "band", "axis", "step", "sigma", "shape");
  if (r.model_rate_fits) std::printf(" %10s %5s", "res.sigma", "shape");
  std::printf(" %12s %12s %7s\n", "predicted", "actual", "act/pre");
  auto dash = [](int width) { std::printf(" %*s", width, "-"); };
  double predicted_total = 0;
  uint64_t actual_total = 0;
  for (size_t g = 0; g < r.gofs.size(); ++g) {
    for (uint32_t level = 0; level <= t.levels; ++level) {
      double predicted = 0;
      for (uint32_t axis = 0; axis < 3; ++axis) {
        std::printf("  %4zu %-4s %-4s %10.4g", g, band_name(level).c_str(), kAxes[axis],
                    static_cast<double>(step_of(r.gofs[g].steps, level, axis)));
        const size_t b = g * per_gof + (level == 0 ? axis : 3 + 3 * (level - 1) + axis);
        if (modelled && b < r.model.size()) {
          const SubbandReport& m = r.model[b];
          std::printf(" %10.4g %5.2f", m.sigma, m.shape);
          if (r.model_rate_fits) std::printf(" %10.4g %5.2f", m.rate_sigma, m.rate_shape);
          std::printf(" %12.0f\n", m.predicted_bits);
          predicted += m.predicted_bits;
        } else {
          dash(10), dash(5);
          if (r.model_rate_fits) dash(10), dash(5);
          dash(12);
          std::printf("\n");
        }
      }
      const uint64_t actual = actual_bits(r.gofs[g], level);
      std::printf("  %4zu %-4s %-4s %10s %10s %5s", g, band_name(level).c_str(), "xyz", "", "", "");
      if (r.model_rate_fits) std::printf(" %10s %5s", "", "");
      if (modelled) {
        std::printf(" %12.0f %12llu", predicted, static_cast<unsigned long long>(actual));
        if (predicted >= 1.0) {
          std::printf(" %7.3f\n", static_cast<double>(actual) / predicted);
        } else {
          std::printf(" %7s\n", "-");
        }
      } else {
        std::printf(" %12s %12llu\n", "-", static_cast<unsigned long long>(actual));
      }
      predicted_total += predicted;
      actual_total += actual;
    }
  }
  if (modelled) {
    std::printf("  all subbands: predicted %.0f bits, actual %llu bits (actual / predicted %.3f)\n", predicted_total,
                static_cast<unsigned long long>(actual_total),
                predicted_total > 0 ? static_cast<double>(actual_total) / predicted_total : 0.0);
  } else {
    std::printf("  all subbands: actual %llu bits\n", static_cast<unsigned long long>(actual_total));
  }
}

Status write_json_file(const std::string& path, const nlohmann::json& j, bool overwrite) {
  const std::string text = j.dump(2) + "\n";
  return write_file_atomic(path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()),
                           overwrite);
}

}  // namespace meshseq::cli
