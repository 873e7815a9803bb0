// Printing and JSON of encode results and .msq reports (shared by encode,
// info and demo).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "meshseq/codec/decoder.h"
#include "meshseq/codec/encoder.h"

namespace meshseq::cli {

// The one summary line of `encode`.
void print_encode_summary(const std::string& output, const codec::EncodeResult& r);

nlohmann::json bits_json(const codec::PartBits& bits);
nlohmann::json encode_report_json(const codec::EncodeResult& r, const codec::EncoderOptions& o);
nlohmann::json msq_report_json(const codec::FileReport& r);

// Per subband (every GOF, LF and each HF level, x y z): step, model (GGD
// sigma and shape, predicted bits; null without a model) and, per level's
// stream (x y z coded together), actual and predicted bits.
struct SubbandTable {
  uint32_t levels = 0;
  std::vector<codec::GofSteps> steps;              // per GOF
  std::vector<std::vector<uint64_t>> actual_bits;  // per GOF and level (0 = LF)
  std::vector<codec::SubbandReport> model;         // (3 + 3L) per GOF, or empty
  bool rate_fits = false;                          // the model has residual fits (default profile)
  std::string model_source;                        // where the model comes from, or why there is none
};
SubbandTable subband_table(const codec::EncodeResult& r);
// From the file's chunks; the model from the 'M' chunk if there is one.
StatusOr<SubbandTable> subband_table(const codec::FileReport& r);
// Adds "model", "subbands", "streams" and the totals to `j`.
void add_subbands_json(const SubbandTable& t, nlohmann::json& j);
void print_subband_table(const SubbandTable& t);
void print_msq_report(const std::string& path, const codec::FileReport& r);

// Writes `j` (pretty, one object) atomically.
Status write_json_file(const std::string& path, const nlohmann::json& j, bool overwrite);

const char* profile_name(codec::Profile p);

}  // namespace meshseq::cli
