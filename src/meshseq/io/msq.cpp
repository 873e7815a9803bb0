// .msq in io: a compressed file read through the codec's decoder, so every
// command that reads animations (convert, eval, info on frames) reads .msq
// too. Writing .msq is `meshseq encode` (the encoder needs its options and
// reads its source twice), so there is no .msq sink.
#include "meshseq/io/io_internal.h"
#include "meshseq/meshseq.h"

namespace meshseq::io::internal {
namespace {

class MsqSource final : public FormatSource {
 public:
  MsqSource(Decoder decoder, std::string path, uint64_t bytes)
      : decoder_(std::move(decoder)), path_(std::move(path)), bytes_(bytes) {}
  const SequenceInfo& info() const override { return decoder_.info(); }
  const Connectivity* connectivity() const override { return decoder_.connectivity(); }
  Status read_frame(uint32_t index, std::span<float> xyz) override { return decoder_.read_frame(index, xyz); }
  std::string frame_location(uint32_t index) const override { return fmt::format("{}: frame {}", path_, index); }
  uint64_t input_bytes() const override { return bytes_; }

 private:
  Decoder decoder_;
  std::string path_;
  uint64_t bytes_;
};

}  // namespace

StatusOr<std::unique_ptr<FormatSource>> open_msq_source(const std::string& path) {
  MESHSEQ_ASSIGN_OR_RETURN(Decoder decoder, Decoder::open_file(path));
  const uint64_t bytes = decoder.bytes();
  return std::unique_ptr<FormatSource>(std::make_unique<MsqSource>(std::move(decoder), path, bytes));
}

Status msq_sink_refused(const std::string& path) {
  return InvalidArgument("{}: .msq files are written by `meshseq encode`", path);
}

}  // namespace meshseq::io::internal
