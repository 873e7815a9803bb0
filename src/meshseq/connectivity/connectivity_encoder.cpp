// Encoder side of the connectivity coders (not in the decoder library).
#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/connectivity/index_delta_coder.h"
#include "meshseq/connectivity/tg_coder.h"

namespace meshseq::connectivity {

namespace {

Encoded encode_with_index_delta(const Connectivity& connectivity) {
  Encoded out;
  out.bytes.push_back(static_cast<uint8_t>(Method::kIndexDelta));
  std::vector<uint8_t> payload = encode_index_delta(connectivity);
  out.bytes.insert(out.bytes.end(), payload.begin(), payload.end());
  out.symbol_bytes = out.bytes.size();
  return out;
}

StatusOr<Encoded> encode_unguarded(const Connectivity& connectivity, const EncodeOptions& options) {
  MESHSEQ_RETURN_IF_ERROR(validate_connectivity(connectivity));
  switch (options.method) {
    case Method::kIndexDelta:
      return encode_with_index_delta(connectivity);
    case Method::kToumaGotsman: {
      auto tg = encode_touma_gotsman(connectivity, options.keep_vertex_order);
      // The general coder takes what TG cannot (see tg_coder.h): it keeps
      // face and vertex order, so decoded_to_input stays empty.
      if (!tg.ok() && tg.status().code() == StatusCode::kLimitExceeded) {
        return encode_with_index_delta(connectivity);
      }
      return tg;
    }
  }
  return InvalidArgument("connectivity: unknown method {}", static_cast<int>(options.method));
}

}  // namespace

StatusOr<Encoded> encode(const Connectivity& connectivity, const EncodeOptions& options) {
  return no_throw("connectivity", [&] { return encode_unguarded(connectivity, options); });
}

}  // namespace meshseq::connectivity
