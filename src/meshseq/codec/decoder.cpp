#include "meshseq/codec/decoder.h"

#include <algorithm>

#include "meshseq/codec/format/model_chunk.h"
#include "meshseq/codec/quantization.h"
#include "meshseq/codec/trajectory_klt.h"
#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/core/file.h"

namespace meshseq {

using namespace codec;

Decoder::Impl::~Impl() {
  pipeline_.reset();
  windows_.reset();
}

StatusOr<std::unique_ptr<Decoder::Impl>> Decoder::Impl::open(std::unique_ptr<ByteSource> source,
                                                             const DecodeOptions& limits) {
  const std::string name = source->name();
  return no_throw(name, [&] { return open_unguarded(std::move(source), limits); });
}

StatusOr<std::unique_ptr<Decoder::Impl>> Decoder::Impl::open_unguarded(std::unique_ptr<ByteSource> source,
                                                                       const DecodeOptions& limits) {
  std::unique_ptr<Impl> d(new Impl());
  d->limits_ = limits;
  const ByteSource& src = *source;
  const std::string& name = src.name();
  MESHSEQ_ASSIGN_OR_RETURN(FileHead head, read_head(src, limits));
  const FileHeader& header = head.header;
  d->file_.header = header;
  d->file_.threads = limits.threads;
  meshseq::connectivity::DecodeLimits climits;
  climits.max_vertices = limits.max_vertices;
  auto conn = meshseq::connectivity::decode(head.connectivity, header.vertex_count, climits);
  if (!conn.ok()) {
    return std::move(conn).take_status().context(fmt::format("{}: offset {}", name, head.connectivity_offset));
  }
  d->connectivity_ = std::move(conn->connectivity);
  d->connectivity_bytes_ = head.connectivity.size();
  d->permutation_bytes_ = conn->permutation_bytes;
  if (d->connectivity_.triangles.size() != header.face_count) {
    return Corrupt("{}: offset {}: connectivity has {} faces, the header says {}", name, head.connectivity_offset,
                   d->connectivity_.triangles.size(), header.face_count);
  }
  MESHSEQ_ASSIGN_OR_RETURN(d->file_.tail, read_tail(src, head));
  d->public_header_ = public_header(header);
  d->public_header_.format_version = head.version;
  d->info_.frame_count = header.frame_count;
  d->info_.vertex_count = header.vertex_count;
  d->info_.frame_rate = header.frame_rate;
  d->info_.start_time = header.start_time;
  d->file_.graph = coding_graph_for(header, d->connectivity_, conn->traversal_order);
  d->source_ = std::move(source);
  d->file_.source = d->source_.get();
  return d;
}

Status Decoder::Impl::prepare_labels(uint32_t g) {
  if (labels_for_ == int64_t{g}) return {};
  // Walk back to the chunk that sent the labels in force at g.
  int64_t from = g;
  for (; from >= 0; --from) {
    if (labels_for_ == from) break;  // known labels, reused up to g
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, file_.read_gof_chunk(static_cast<uint32_t>(from)));
    auto p = decode_gof_payload(bytes, file_.header, static_cast<uint32_t>(from), {}, file_.graph, {},
                                DecodeDepth::kLabels, limits_.threads);
    if (!p.ok()) return std::move(p).take_status().context(fmt::format("{}: GOF {}", source_->name(), from));
    if (p->cluster_mode == ClusterMode::kNew) {
      labels_ = std::move(p->labels);
      break;
    }
    if (p->cluster_mode == ClusterMode::kSingle) {
      labels_.clear();
      break;
    }
  }
  if (from < 0) return Corrupt("{}: GOF {} reuses cluster labels that no GOF sent", source_->name(), g);
  labels_for_ = g;
  return {};
}

Status Decoder::Impl::prepare_first_frame(uint32_t g) {
  if (g == 0 || first_frame_for_ == int64_t{g}) return {};
  // Frame 0 of GOF g is the look-ahead LF value of chunk g - 1. When LF
  // streams refer to their GOF's frame 0, that needs the chain of LF streams
  // from the last frame 0 known (or from the start).
  uint32_t from = g - 1;
  if (lf_refers_to_first_frame(file_.header)) {
    from = first_frame_for_ >= 1 && first_frame_for_ < int64_t{g} ? static_cast<uint32_t>(first_frame_for_) : 0;
  }
  for (uint32_t h = from; h < g; ++h) {
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, file_.read_gof_chunk(h));
    const bool known = h > 0 && first_frame_for_ == int64_t{h};
    auto p = decode_gof_payload(bytes, file_.header, h, {}, file_.graph,
                                known ? std::span<const float>(first_frame_) : std::span<const float>(),
                                DecodeDepth::kLowFrequency, limits_.threads);
    if (!p.ok()) return std::move(p).take_status().context(fmt::format("{}: GOF {}", source_->name(), h));
    first_frame_.resize(file_.stride());
    dequantize_frame(p->q.data() + size_t{p->frames} * file_.stride(), file_.stride(), p->steps.lf,
                     value_shift(file_.header), first_frame_.data());
    first_frame_for_ = h + 1;
  }
  return {};
}

codec::WindowDecoder& Decoder::Impl::window_decoder() {
  if (!windows_) windows_ = std::make_unique<WindowDecoder>(file_, limits_.threads);
  return *windows_;
}

template <typename T>
T Decoder::Impl::forget_after_out_of_memory(T result) {
  if (!result.ok() && result.status().code() == StatusCode::kOutOfMemory) {
    // Nothing decoded so far is trusted after an allocation failed midway.
    if (pipeline_) pipeline_->cancel();
    windows_.reset();
    current_ = labels_for_ = first_frame_for_ = -1;
  }
  return result;
}

StatusOr<std::span<const float>> Decoder::Impl::decode_gof(uint32_t g) {
  return forget_after_out_of_memory(no_throw(source_->name(), [&] { return decode_gof_unguarded(g); }));
}

Status Decoder::Impl::prepare(uint32_t g) {
  MESHSEQ_RETURN_IF_ERROR(prepare_first_frame(g));
  // The labels in force before g (for a chunk that reuses them).
  if (g > 0 && file_.header.clusters > 1 && labels_for_ != int64_t{g} - 1) {
    MESHSEQ_RETURN_IF_ERROR(prepare_labels(g - 1));
  }
  return {};
}

StatusOr<std::span<const float>> Decoder::Impl::decode_gof_unguarded(uint32_t g) {
  if (g >= gof_count()) return InvalidArgument("{}: GOF {} of {}", source_->name(), g, gof_count());
  const size_t stride = file_.stride();
  if (file_.header.transform == Transform::kKlt) {
    if (current_ != int64_t{g}) {
      current_ = -1;
      MESHSEQ_RETURN_IF_ERROR(window_decoder().decode_window(g, frames_));
      current_ = g;
    }
    return std::span<const float>(frames_).first(size_t{file_.header.gof_frames(g)} * stride);
  }
  const GofLayout layout = gof_layout_for(file_.header, g);
  if (current_ != int64_t{g}) {
    current_ = -1;
    if (!pipeline_tried_) {
      pipeline_tried_ = true;
      pipeline_ = DecodePipeline::create(file_, limits_.threads);
    }
    if (pipeline_) {
      MESHSEQ_RETURN_IF_ERROR(pipeline_->decode(
          g, [&] { return prepare(g); }, labels_, first_frame_, frames_));
    } else {
      MESHSEQ_RETURN_IF_ERROR(prepare(g));
      MESHSEQ_RETURN_IF_ERROR(decode_gof_now(file_, g, labels_, first_frame_, frames_));
    }
    labels_for_ = g;
    if (layout.has_lookahead) {
      first_frame_.assign(frames_.end() - static_cast<std::ptrdiff_t>(stride), frames_.end());
      first_frame_for_ = g + 1;
    }
    current_ = g;
  }
  return std::span<const float>(frames_).first(size_t{layout.frames} * stride);
}

Status Decoder::Impl::read_frame(uint32_t index, std::span<float> xyz) {
  if (index >= info_.frame_count || xyz.size() != info_.floats_per_frame()) {
    return InvalidArgument("{}: frame {} of {} requested", source_->name(), index, info_.frame_count);
  }
  uint32_t first = 0;
  MESHSEQ_ASSIGN_OR_RETURN(std::span<const float> frames, read_block(index, &first));
  const size_t stride = info_.floats_per_frame();
  std::copy_n(frames.begin() + static_cast<std::ptrdiff_t>((index - first) * stride), stride, xyz.begin());
  return {};
}

StatusOr<std::span<const float>> Decoder::Impl::read_block(uint32_t index, uint32_t* first) {
  if (index >= info_.frame_count) {
    return InvalidArgument("{}: frame {} of {} requested", source_->name(), index, info_.frame_count);
  }
  if (file_.header.transform == Transform::kKlt) {
    // Blocks of a few frames of a window, made on demand (window_decoder.h).
    return forget_after_out_of_memory(
        no_throw(source_->name(), [&] { return window_decoder().read_block(index, first); }));
  }
  const uint32_t g = index / file_.header.gof_size;
  *first = g * file_.header.gof_size;
  return decode_gof(g);
}

StatusOr<BitReport> Decoder::Impl::report() const {
  return no_throw(source_->name(), [&] { return report_unguarded(); });
}

StatusOr<BitReport> Decoder::Impl::report_unguarded() const {
  BitReport r;
  PartBits& bits = r.parts;
  bits.connectivity = 8 * (connectivity_bytes_ - permutation_bytes_);
  bits.permutation = 8 * permutation_bytes_;
  bits.hf.assign(file_.header.levels, 0);
  for (uint32_t g = 0; g < gof_count(); ++g) {
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, file_.read_gof_chunk(g));
    if (file_.header.transform == Transform::kKlt) {
      auto w = parse_window_chunk(bytes, file_.header, g);
      if (!w.ok()) return std::move(w).take_status().context(file_.gof_context(g));
      r.gofs.push_back(window_report(*w, bytes.size() + kChunkOverhead));
      bits.basis += 8 * r.gofs.back().basis_bytes;
      bits.coefficients += 8 * r.gofs.back().coefficient_bytes;
      continue;
    }
    auto p = decode_gof_payload(bytes, file_.header, g, {}, file_.graph, {}, DecodeDepth::kFraming);
    if (!p.ok()) return std::move(p).take_status().context(fmt::format("{}: GOF {}", source_->name(), g));
    GofReport gof;
    gof.first_frame = p->first_frame;
    gof.frames = p->frames;
    gof.bytes = bytes.size() + kChunkOverhead;
    gof.steps = p->steps;
    gof.compensation_bytes = p->label_bytes + p->displacement_bytes;
    gof.lf_bytes = p->lf_bytes;
    gof.hf_bytes.assign(p->hf_bytes.begin(), p->hf_bytes.end());
    bits.compensation += 8 * gof.compensation_bytes;
    bits.lf += 8 * gof.lf_bytes;
    for (size_t j = 0; j < gof.hf_bytes.size(); ++j) bits.hf[j] += 8 * gof.hf_bytes[j];
    r.gofs.push_back(std::move(gof));
  }
  if (file_.tail.model_offset != 0) {
    std::vector<uint8_t> payload;
    uint64_t next = 0;
    MESHSEQ_RETURN_IF_ERROR(read_chunk(*source_, file_.tail.model_offset, ChunkType::kModel, &payload, &next));
    bits.model = 8 * (payload.size() + kChunkOverhead);
    auto model = parse_model(payload, gof_count(), file_.header.levels);
    if (!model.ok()) return std::move(model).take_status().context(source_->name());
    r.model = std::move(*model);
    for (SubbandReport& s : r.model) {
      const GofSteps& steps = r.gofs[s.gof].steps;
      s.step = s.level == 0 ? steps.lf[s.axis] : steps.hf[s.level - 1][s.axis];
      r.model_rate_fits = r.model_rate_fits || s.rate_sigma > 0;
    }
  }
  bits.header = 8 * source_->size() - bits.total();
  return r;
}

// The public Decoder: its Impl, and the frames of a GOF as frames.

Decoder::Decoder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Decoder::Decoder(Decoder&&) noexcept = default;
Decoder& Decoder::operator=(Decoder&&) noexcept = default;
Decoder::~Decoder() = default;

StatusOr<Decoder> Decoder::open(std::span<const uint8_t> bytes, const DecodeOptions& options, const std::string& name) {
  return no_throw(name, [&]() -> StatusOr<Decoder> {
    MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<Impl> impl,
                             Impl::open(std::make_unique<MemoryByteSource>(bytes, name), options));
    return Decoder(std::move(impl));
  });
}

StatusOr<Decoder> Decoder::open_file(const std::string& path, const DecodeOptions& options) {
  return no_throw(path, [&]() -> StatusOr<Decoder> {
    MESHSEQ_ASSIGN_OR_RETURN(InputFile file, InputFile::open(path));
    MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<Impl> impl,
                             Impl::open(std::make_unique<InputFile>(std::move(file)), options));
    return Decoder(std::move(impl));
  });
}

const Header& Decoder::header() const { return impl_->header(); }
uint64_t Decoder::bytes() const { return impl_->bytes(); }
std::span<const Triangle> Decoder::faces() const { return impl_->connectivity().triangles; }
const SequenceInfo& Decoder::info() const { return impl_->info(); }
const Connectivity* Decoder::connectivity() const { return &impl_->connectivity(); }
StatusOr<std::span<const float>> Decoder::decode_gof(uint32_t g) { return impl_->decode_gof(g); }
Status Decoder::read_frame(uint32_t index, std::span<float> xyz) { return impl_->read_frame(index, xyz); }
StatusOr<std::span<const float>> Decoder::read_block(uint32_t index, uint32_t* first) {
  return impl_->read_block(index, first);
}
StatusOr<BitReport> Decoder::report() const { return impl_->report(); }

}  // namespace meshseq
