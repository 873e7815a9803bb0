// meshseq: compression of animated triangle meshes with fixed connectivity
// (one face list, many frames of vertex positions) into .msq files.
//
// This is the library's one public header; everything under src/ is
// internal. It needs only the C++20 standard library. Its comments are the
// contract: what a function takes, gives, owns and promises.
//
// Conventions, everywhere below:
// - Errors: no exception leaves the library. A function that can fail
//   returns a Status (or a StatusOr<T>, a T or a Status) whose message is one
//   line naming the place: "walk.msq: GOF 2 (offset 26965): GOF HF level 1
//   stream corrupt at frame 91, x: unknown predictor 7". Memory that cannot
//   be had is a kOutOfMemory Status, not std::bad_alloc.
// - Untrusted input: a .msq file may be truncated, corrupted or hostile. The
//   decoder checks every count against DecodeOptions' limits and against the
//   bytes present before it allocates, verifies every chunk's CRC, and never
//   returns a coordinate that is not finite.
// - Positions: frame-major, interleaved; frame[3 * i + c] is coordinate c
//   (x, y, z) of vertex i, float32. A sequence of F frames and V vertices in
//   memory is F x V x 3 floats, frame after frame.
// - Threads: a Decoder is used by one thread at a time (it runs worker
//   threads of its own, which it stops before its destructor returns).
//   Distinct decoders, and concurrent encode() calls, are independent.
#pragma once

#include <array>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace meshseq {

// ---------------------------------------------------------------------------
// Errors

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  // the caller asked for something impossible (usage)
  kIoError,          // open/read/write/rename failed
  kCorrupt,          // the input's bytes are not a valid file of the format
  kTruncated,        // the input ends early
  kUnsupported,      // valid but not handled (format version, feature)
  kLimitExceeded,    // valid but beyond a documented limit (DecodeOptions)
  kOutOfMemory,      // within the limits, but memory could not be had
  kInternal,         // a bug in meshseq
};

// "ok", "corrupt", ... (a static string).
const char* status_code_name(StatusCode code);

// Success, or a failure: a code (to branch on) and one human-readable line.
class [[nodiscard]] Status {
 public:
  Status() = default;  // ok
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {
    assert(code != StatusCode::kOk);
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Prepends "prefix: " to the message (no-op on success).
  Status context(std::string_view prefix) && {
    if (!ok()) message_ = std::string(prefix) + ": " + message_;
    return std::move(*this);
  }
  Status context(std::string_view prefix) const& {
    Status copy = *this;
    return std::move(copy).context(prefix);
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

// A value or the Status of why there is none. Read the value only when ok().
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}         // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT
    assert(!status_.ok());
    if (status_.ok()) status_ = Status(StatusCode::kInternal, "StatusOr built from an ok Status");
  }

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  Status take_status() && { return std::move(status_); }

  T& value() & {
    assert(ok());
    return *value_;
  }
  const T& value() const& {
    assert(ok());
    return *value_;
  }
  T&& value() && {
    assert(ok());
    return std::move(*value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }

 private:
  Status status_;
  std::optional<T> value_;
};

// ---------------------------------------------------------------------------
// Sequences

// Three vertex indices, counter-clockwise seen from the front.
using Triangle = std::array<uint32_t, 3>;

// The face list, fixed for the whole animation.
struct Connectivity {
  uint32_t vertex_count = 0;
  std::vector<Triangle> triangles;

  bool operator==(const Connectivity&) const = default;
};

struct SequenceInfo {
  uint32_t frame_count = 0;
  uint32_t vertex_count = 0;
  // Frames per second where known, else 0.
  double frame_rate = 0.0;
  // Time of the first frame in the source format's unit (kept, not used).
  double start_time = 0.0;

  size_t floats_per_frame() const { return static_cast<size_t>(vertex_count) * 3; }
};

// Frames on request: what encode() reads, and what a Decoder is. A source
// is random access; reading in increasing order is the fast path.
class FrameSource {
 public:
  virtual ~FrameSource() = default;

  virtual const SequenceInfo& info() const = 0;
  // The faces, or nullptr for a point cloud (then no face is coded).
  virtual const Connectivity* connectivity() const = 0;
  // Fills `xyz` (3 x vertex_count floats) with frame `index` < frame_count.
  virtual Status read_frame(uint32_t index, std::span<float> xyz) = 0;
  // For sources that make frames in blocks (a Decoder: a GOF at a time, or
  // for a trajectory-KLT file a few frames of a window): the frames of the
  // block holding frame `index`, back to back, from frame *first on, valid
  // until the next call on the source. Other sources keep this default, an
  // empty span (callers then use read_frame()).
  virtual StatusOr<std::span<const float>> read_block(uint32_t /*index*/, uint32_t* /*first*/) {
    return std::span<const float>();
  }
};

// Frames taken in order (the encoder's reconstruction, for instance).
class FrameSink {
 public:
  virtual ~FrameSink() = default;

  // Takes the next frame (3 x vertex_count floats).
  virtual Status write_frame(std::span<const float> xyz) = 0;
  // Called once after the last frame.
  virtual Status finish() = 0;
};

// ---------------------------------------------------------------------------
// Encoding

enum class Profile : uint8_t {
  // The best coder meshseq has: spatial prediction over the mesh, four-tap
  // temporal prediction, the rate planned over the whole sequence.
  kDefault = 0,
  // Exactly the coder of Boulfani and Antonini, "Scan-based compression of
  // 3D mesh sequences with geometry compensation" (its bitstream is frozen).
  kPaper = 1,
};

// The temporal transform of the default profile.
enum class TemporalTransform : uint8_t {
  // The scan-based (2,0) lifting over GOFs (the paper's; format version 2).
  kLifting = 0,
  // A trajectory KLT per window of frames: principal components of the
  // vertices' trajectories, the basis sent with the window (format version
  // 3). Far fewer bits on animations; the default of Profile::kDefault.
  kKlt = 1,
};

// How a rate (target_bpvf) or error (target_kg) target is spread over the
// groups of frames (GOFs).
enum class RatePlan : uint8_t {
  kAuto,      // kSequence for Profile::kDefault, kGof for Profile::kPaper
  kSequence,  // one Lagrange multiplier planned over the sequence (two passes)
  kGof,       // each GOF the budget of its frames (the paper's scan-based mode)
};

// What `meshseq encode` sets. The defaults are the tool's.
struct EncodeOptions {
  Profile profile = Profile::kDefault;
  // Rate control, one of three modes:
  //   target_bpvf: bits per vertex per frame, every byte of the file counted;
  //   target_kg:   a KG error in percent;
  //   neither:     one quantizer step for every subband, the first frame's
  //                bounding-box diagonal x 2^-quality.
  std::optional<double> target_bpvf;  // (0, 1000); not with target_kg
  std::optional<double> target_kg;    // (0, 100)
  double quality = 10.0;              // (-30, 40)
  RatePlan rate_plan = RatePlan::kAuto;
  // Frames per GOF, a multiple of 2^levels; 0: the whole sequence as one GOF
  // (the encoder holds a GOF in memory, so memory grows with it).
  uint32_t gof = 32;
  uint32_t levels = 4;  // temporal lifting levels, 0..10
  // Unset: kKlt for Profile::kDefault, kLifting for Profile::kPaper (which
  // has only the lifting). With kKlt, gof, levels, clusters and compensation
  // do not apply.
  std::optional<TemporalTransform> transform;
  // kKlt: frames per window, 1..256; 0: the sequence in windows of nearly
  // equal length, at most 256 frames each (the encoder holds a window in
  // memory).
  uint32_t window = 0;
  // Displacement clusters per frame, 1..64; unset: 4 for Profile::kPaper, 1
  // otherwise.
  std::optional<uint32_t> clusters;
  bool compensation = true;  // geometry compensation
  // Send the permutation that restores the input vertex order (3-7 bits per
  // vertex, once). Without it the decoded vertices come in the connectivity
  // coder's order, consistently in the faces and every frame.
  bool keep_vertex_order = true;
  // Keep the bit allocation's model in the file (an optional chunk that
  // decoders skip, about 130 bytes per GOF, counted in target_bpvf), so that
  // Decoder::report() can show it. Needs target_bpvf or target_kg.
  bool keep_model = false;
  // Threads, the calling one included: 0 one per core, 1 the calling thread
  // alone, n at most n. The output does not depend on it.
  uint32_t threads = 0;
  // Called on the calling thread after each GOF with the frames done so far.
  std::function<void(uint32_t done, uint32_t total)> progress;
};

// InvalidArgument naming the option when `options` cannot be used.
Status validate(const EncodeOptions& options);

// A .msq file's header: what a decoder learns when it opens the file.
struct Header {
  uint16_t format_version = 0;
  uint32_t frame_count = 0;
  uint32_t vertex_count = 0;
  uint32_t face_count = 0;
  double frame_rate = 0.0;
  double start_time = 0.0;
  Profile profile = Profile::kDefault;
  TemporalTransform transform = TemporalTransform::kLifting;
  uint32_t gof_size = 0;  // frames per GOF (or KLT window); the last may be shorter
  uint32_t gof_count = 0;
  uint32_t levels = 0;
  uint32_t clusters = 0;
  bool compensation = false;
  float bbox_diagonal = 0.0f;  // of the first frame
};

// Bits spent on each part of a file; they add up to the file's size.
struct PartBits {
  uint64_t header = 0;        // preamble, header, chunk framing, steps, index, trailer
  uint64_t connectivity = 0;  // connectivity symbols
  uint64_t permutation = 0;   // restoring the input vertex order
  uint64_t compensation = 0;  // cluster labels and displacement vectors
  uint64_t lf = 0;            // the low-frequency subband
  std::vector<uint64_t> hf;   // each high-frequency level, the finest (1) first
  uint64_t model = 0;         // the optional model chunk (keep_model), framing included
  uint64_t basis = 0;         // trajectory KLT: the basis vectors
  uint64_t coefficients = 0;  // trajectory KLT: the coefficient fields
  uint64_t total() const {
    uint64_t t = header + connectivity + permutation + compensation + lf + model + basis + coefficients;
    for (uint64_t b : hf) t += b;
    return t;
  }
};

// The quantizer steps of one GOF, per axis (x y z).
struct GofSteps {
  std::array<float, 3> lf{};
  std::vector<std::array<float, 3>> hf;  // hf[j - 1]: level j
};

// One GOF of a file.
struct GofReport {
  uint32_t first_frame = 0;
  uint32_t frames = 0;
  uint64_t bytes = 0;  // of its chunk, framing included
  GofSteps steps;
  // The lengths of its entropy-coded streams (x, y and z of a subband are
  // coded together: there is no per-axis figure).
  uint64_t compensation_bytes = 0;  // cluster labels and displacement vectors
  uint64_t lf_bytes = 0;
  std::vector<uint64_t> hf_bytes;  // per level, the finest first
  // A window of the trajectory KLT: its components, basis and coefficient
  // streams (steps.lf holds the coefficients' step).
  uint32_t components = 0;
  uint64_t basis_bytes = 0, coefficient_bytes = 0;
};

// What the bit allocation modelled for one subband of one GOF.
struct SubbandReport {
  uint32_t gof = 0;
  uint32_t level = 0;  // 0: LF; j: HF level j
  uint32_t axis = 0;   // 0 x, 1 y, 2 z
  // The generalized Gaussian fitted to the coefficients (LF: to their
  // differences along the coding order); it gives the distortion (and, in
  // Profile::kPaper, the rate).
  double sigma = 0.0, shape = 0.0;
  // Profile::kDefault: the fit of the spatial prediction residuals, which
  // gives the rate; 0 where the rate comes from (sigma, shape).
  double rate_sigma = 0.0, rate_shape = 0.0;
  float step = 0.0f;            // as coded
  double predicted_bits = 0.0;  // by the model at `step`, times `correction`
  double correction = 1.0;      // actual / modelled bits of the level, learnt on the GOFs before
};

// Where a file's bits went.
struct BitReport {
  PartBits parts;
  std::vector<GofReport> gofs;
  // (3 + 3 levels) per GOF, GOF after GOF, LF x y z then each HF level from
  // the finest; empty where no model was used (quality mode) or kept.
  std::vector<SubbandReport> model;
  bool model_rate_fits = false;  // the model has rate_sigma / rate_shape
};

// The error of a reconstruction against the original.
struct ReconstructionError {
  double kg_error_percent = 0.0;  // 100 ||G - G'|| / ||G - E(G)||, E(G) the per-frame means
  double rmse = 0.0;              // root mean square Euclidean vertex error
  double max_abs_error = 0.0;     // largest coordinate difference
  double psnr_db = 0.0;           // 20 log10(first frame's bbox diagonal / rmse); +inf if exact
};

struct EncodeResult {
  Header header;
  uint64_t bytes = 0;  // of the file
  double bpvf = 0.0;   // 8 bytes / (vertices x frames)
  BitReport report;
  // Of the reconstruction, which is bit for bit what decoding the file gives.
  ReconstructionError error;
  double seconds = 0.0;
  uint32_t attempts = 0;  // GOF encodings, the rate control's retries included
};

// Encodes `source` (its frames read in order, one GOF and the next frame at
// a time: memory depends on the GOF size, not on the sequence's length) into
// `*out` (replaced). With `reconstruction`, the decoded frames (exactly what
// decoding `*out` gives) are written to it in order and it is finished.
// Coordinates must be finite and within +-2^64.
StatusOr<EncodeResult> encode(FrameSource& source, const EncodeOptions& options, std::vector<uint8_t>* out,
                              FrameSink* reconstruction = nullptr);

// The same into the file at `path`, written to a temporary file beside it
// and renamed when complete: a failed encode leaves no file and an existing
// one untouched. An existing file is refused (IoError) unless `overwrite`.
StatusOr<EncodeResult> encode_file(FrameSource& source, const EncodeOptions& options, const std::string& path,
                                   bool overwrite = false, FrameSink* reconstruction = nullptr);

// From memory: `positions` holds info.frame_count x info.vertex_count x 3
// floats; `faces` the triangles (empty for a point cloud). With
// `reconstruction`, it receives the decoded frames in the same layout.
StatusOr<EncodeResult> encode(const SequenceInfo& info, std::span<const float> positions,
                              std::span<const Triangle> faces, const EncodeOptions& options, std::vector<uint8_t>* out,
                              std::vector<float>* reconstruction = nullptr);
StatusOr<EncodeResult> encode_file(const SequenceInfo& info, std::span<const float> positions,
                                   std::span<const Triangle> faces, const EncodeOptions& options,
                                   const std::string& path, bool overwrite = false,
                                   std::vector<float>* reconstruction = nullptr);

// ---------------------------------------------------------------------------
// Decoding

struct DecodeOptions {
  // Threads, the calling one included: 0 one per core, 1 the calling thread
  // alone, n at most n. With more than one, reading in order decodes the
  // next GOF on worker threads while the current one is returned.
  uint32_t threads = 0;
  // Limits checked before anything is allocated (kLimitExceeded beyond).
  uint32_t max_vertices = 1u << 26;
  uint32_t max_frames = 1u << 30;
  uint64_t max_gof_bytes = uint64_t{4} << 30;  // working memory of one GOF
};

// A .msq file, decoded GOF by GOF (or frame by frame, in order or at
// random). Reading in order decodes each GOF once; a jump to frame k decodes
// what its GOF depends on first (a few values of the GOFs before it).
//
// A Decoder is a value (movable, not copyable); a moved-from Decoder may
// only be destroyed or assigned to. It is also a FrameSource, so anything
// that reads frames reads a .msq file.
class Decoder final : public FrameSource {
 public:
  // Opens `bytes`, which must stay alive and unchanged as long as the
  // Decoder: GOFs are read from them when decoded. `name` is used in
  // messages. Reads the header, the faces and the index; decodes no GOF.
  static StatusOr<Decoder> open(std::span<const uint8_t> bytes, const DecodeOptions& options = {},
                                const std::string& name = "memory");
  // Opens the file at `path` (kept open by the Decoder).
  static StatusOr<Decoder> open_file(const std::string& path, const DecodeOptions& options = {});

  Decoder(Decoder&&) noexcept;
  Decoder& operator=(Decoder&&) noexcept;
  ~Decoder() override;

  const Header& header() const;
  uint64_t bytes() const;  // of the file or buffer
  // The faces (in the coder's order; each keeps its orientation). Valid as
  // long as the Decoder.
  std::span<const Triangle> faces() const;

  // GOF g holds frames [g header().gof_size, min((g + 1) gof_size, frames)).
  // Returns its frames (frames x vertices x 3 floats), valid until the next
  // call of decode_gof(), read_frame() or read_block() or the Decoder's end.
  StatusOr<std::span<const float>> decode_gof(uint32_t g);

  // FrameSource: the header's frame and vertex counts, the faces, one frame
  // copied into `xyz`, and the GOF holding a frame as a block.
  const SequenceInfo& info() const override;
  const Connectivity* connectivity() const override;
  Status read_frame(uint32_t index, std::span<float> xyz) override;
  StatusOr<std::span<const float>> read_block(uint32_t index, uint32_t* first) override;

  // Bits per part and per GOF, from the chunks' framing (no entropy
  // decoding), and the encoder's model if the file keeps one.
  StatusOr<BitReport> report() const;

  // The implementation (src/meshseq/codec/decoder.h; not part of the API).
  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  explicit Decoder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------
// Reading and writing animations
//
// The formats `meshseq convert` reads, chosen from the path: .pc2 and .mdd
// point caches (their faces from a separate OBJ), a folder of .obj files or
// a printf pattern ("frames/f_%04d.obj"), a single .obj (one frame), .gltf
// and .glb morph-target animations, and .msq (decoded). docs/FORMATS.md
// describes each. Every reader treats its file as untrusted (counts checked
// against the file size before anything is allocated); a failure is one
// Status naming the file and the place (frame, line, byte offset).

struct ReadOptions {
  // An OBJ whose faces give a point cache its connectivity (the same vertex
  // count). Ignored, with a note, for formats that carry their own faces.
  std::string mesh_path;
  // First frame number of a printf-pattern OBJ sequence; unset: 0 when that
  // file exists, else 1.
  std::optional<uint32_t> start_number;
  // Receives notes that are not errors (polygons triangulated, mesh_path
  // ignored); unset: they are printed on stderr as "meshseq: note: ...".
  std::function<void(const std::string&)> note;
};

// Opens the animation at `path` to be read frame by frame (seekable formats
// load only the frame asked for). Refuses an empty sequence and faces that
// reference missing vertices; reading a frame that holds a NaN or an
// infinite coordinate fails. connectivity() is nullptr for a point cache
// opened without a mesh.
StatusOr<std::unique_ptr<FrameSource>> open_sequence(const std::string& path, const ReadOptions& options = {});

// A whole animation in memory.
struct SequenceData {
  SequenceInfo info;
  std::vector<float> positions;              // info.frame_count x info.vertex_count x 3
  std::optional<Connectivity> connectivity;  // none for a point cache read without a mesh
};

// Reads every frame of the animation at `path` into memory.
StatusOr<SequenceData> read_sequence(const std::string& path, const ReadOptions& options = {});

struct WriteOptions {
  bool overwrite = false;     // replace an existing output (else InvalidArgument)
  uint32_t start_number = 1;  // number of the first file of an OBJ sequence
};

// Creates the animation at `path` in any format above but .msq (which
// encode_file() writes), to be written frame by frame: exactly
// info.frame_count frames, then finish(). Nothing appears at `path` before
// finish() succeeds; an existing output is refused here, before any frame,
// unless options.overwrite. `connectivity` may be nullptr for point caches;
// OBJ and glTF need it (its vertex_count must be info.vertex_count).
StatusOr<std::unique_ptr<FrameSink>> create_sequence(const std::string& path, const SequenceInfo& info,
                                                     const Connectivity* connectivity,
                                                     const WriteOptions& options = {});

// Writes a whole animation from memory: `positions` holds info.frame_count x
// info.vertex_count x 3 floats.
Status write_sequence(const std::string& path, const SequenceInfo& info, std::span<const float> positions,
                      const Connectivity* connectivity, const WriteOptions& options = {});

// ---------------------------------------------------------------------------
// Error metrics

// The error of `test` against `reference` (ReconstructionError says what
// each metric is), reading both frame by frame: memory does not grow with
// the sequence. InvalidArgument when their frame or vertex counts differ.
StatusOr<ReconstructionError> compare(FrameSource& reference, FrameSource& test);

// The same from memory: `reference` and `test` each hold info.frame_count x
// info.vertex_count x 3 floats (InvalidArgument otherwise).
StatusOr<ReconstructionError> compare(const SequenceInfo& info, std::span<const float> reference,
                                      std::span<const float> test);

}  // namespace meshseq
