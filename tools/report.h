// Printing and JSON of encode results and .msq reports (shared by encode,
// info and demo).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "meshseq/core/status.h"
#include "meshseq/meshseq.h"

namespace meshseq::cli {

// The one summary line of `encode`.
void print_encode_summary(const std::string& output, const EncodeResult& r);

nlohmann::json bits_json(const PartBits& bits);
nlohmann::json encode_report_json(const EncodeResult& r, const EncodeOptions& o);
// `info --json` of a .msq file.
nlohmann::json msq_report_json(const Header& h, uint64_t bytes, const BitReport& r);

// Per subband (every GOF, LF and each HF level, x y z): step, model (GGD
// sigma and shape, predicted bits; null without a model) and, per level's
// stream (x y z coded together), actual and predicted bits.
struct SubbandTable {
  uint32_t levels = 0;
  const BitReport* report = nullptr;
  std::string model_source;  // where the model comes from, or why there is none
};
// Of an encode, or (`from_file`) of a file's chunks (the model from its
// 'M' chunk if it keeps one).
SubbandTable subband_table(const BitReport& r, uint32_t levels, bool from_file);
// Adds "model", "subbands", "streams" and the totals to `j`.
void add_subbands_json(const SubbandTable& t, nlohmann::json& j);
void print_subband_table(const SubbandTable& t);
void print_msq_report(const std::string& path, const Header& h, uint64_t bytes, const BitReport& r);

// Writes `j` (pretty, one object) atomically.
Status write_json_file(const std::string& path, const nlohmann::json& j, bool overwrite);

const char* profile_name(Profile p);
const char* transform_name(TemporalTransform t);

}  // namespace meshseq::cli
