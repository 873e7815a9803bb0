// Opening animation files by their path: the format is chosen from the
// extension (or, for OBJ sequences, from the path being a folder or a printf
// pattern). Every reader treats its input as untrusted: counts are checked
// against the file size before anything is allocated, and every failure is
// one Status naming the file and the place (frame, line, byte offset).
//
// docs/FORMATS.md describes what each format reads and writes and the
// decisions taken where the formats are loose (MDD's extra block, OBJ
// sequence numbering, the exact glTF morph-target scheme, frame rates).
//
// Numbering in messages: frames and vertices count from 0 (as read_frame()
// does), OBJ lines, faces and vertex indices from 1 (as the file does).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "meshseq/core/sequence.h"

namespace meshseq::io {

enum class Format {
  kPc2,          // .pc2 point cache (connectivity from a separate OBJ)
  kMdd,          // .mdd point cache (connectivity from a separate OBJ)
  kObjSequence,  // a folder of .obj files or a printf pattern ("f_%04d.obj")
  kObj,          // a single .obj (one frame)
  kGltf,         // .gltf morph-target animation
  kGlb,          // .glb morph-target animation
  kMsq,          // meshseq compressed file
};

const char* format_name(Format f);
// From the name alone, except that an existing folder is an OBJ sequence.
// InvalidArgument when the name says nothing (the CLI's usage error).
StatusOr<Format> format_from_path(const std::string& path);

struct SourceOptions {
  // OBJ whose faces give the connectivity of a point cache (--mesh). Its
  // vertex count must equal the cache's. Ignored (with a note) for formats
  // that carry their own faces.
  std::string mesh_path;
  // First frame number of a printf-pattern OBJ sequence. Unset: 0 when that
  // file exists, else 1.
  std::optional<uint32_t> start_number;
  // Receives notes that are not errors (polygons triangulated, --mesh
  // ignored, ...). Unset: printed on stderr as "meshseq: note: ...".
  std::function<void(const std::string&)> note;
};

// Opens any readable format, .msq included (decoded frame by frame).
//
// The returned source is wrapped in one checker shared by every format: it
// refuses empty sequences (0 frames or 0 vertices) and faces referencing
// missing vertices when it opens, and a frame holding a NaN or an infinite
// coordinate when it is read ("file: frame 3: vertex 17: y is NaN").
StatusOr<std::unique_ptr<FrameSource>> open_source(const std::string& path, const SourceOptions& options = {});

// open_source() plus what `info` reports beyond SequenceInfo.
struct OpenedSource {
  std::unique_ptr<FrameSource> source;
  Format format = Format::kPc2;
  uint64_t input_bytes = 0;  // bytes of every file making up the input
};
StatusOr<OpenedSource> open_source_described(const std::string& path, const SourceOptions& options = {});

struct SinkOptions {
  bool overwrite = false;  // -y
  // Number of the first frame file written to an OBJ sequence (pattern or
  // folder output).
  uint32_t start_number = 1;
};

// Creates a sink for `path`. `connectivity` may be nullptr for point caches;
// formats that store faces (OBJ, glTF) require it. Nothing appears at `path`
// until finish() succeeds; without overwrite an existing output is refused
// here, before any frame is written. The sink expects exactly
// info.frame_count frames.
StatusOr<std::unique_ptr<FrameSink>> open_sink(const std::string& path, const SequenceInfo& info,
                                               const Connectivity* connectivity, const SinkOptions& options = {});

// The refusal open_sink() would make for an existing output, checked from the
// path alone (the frame count is not known yet), so that a command can refuse
// before it does any work. Also rejects names of no known format.
Status check_sink_path(const std::string& path, const SinkOptions& options = {});

}  // namespace meshseq::io
