// Draco 1.5 (google/draco, the Debian package) compressing every frame on its
// own: what a user of glTF tools gets today (KHR_draco_mesh_compression holds
// one such mesh per frame). Positions quantized to `qp` bits, compression
// level 7 (encoder and decoder speed 3, as `draco_encoder -cl 7`), one full
// mesh per frame, connectivity included; the file is the frames' Draco
// buffers, each with a varint length, after a 13-byte header.
//
// Draco renumbers vertices. The correspondence back to the input order is
// recovered exactly, never by nearest neighbours: a second pass encodes each
// frame with one more attribute, a generic uint32 holding the input vertex
// id (lossless), checks that its decoded positions are bit for bit those of
// the first pass in the same point order, and stores the ids in the
// uncounted correspondence file. Only the first pass's bytes are counted.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "rd_common.h"

namespace meshseq::rd {

struct DracoOptions {
  int qp = 11;    // position quantization bits
  int level = 7;  // compression level 0..10 (speed = 10 - level)
};

StatusOr<EncodeReport> draco_encode(const Sequence& sequence, const DracoOptions& options, std::vector<uint8_t>* file);
// The second, uncounted pass.
StatusOr<Correspondence> draco_correspondence(const Sequence& sequence, const DracoOptions& options);
StatusOr<Sequence> draco_decode(std::span<const uint8_t> file, const Correspondence& ids, const std::string& name);

}  // namespace meshseq::rd
