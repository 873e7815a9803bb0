// Decoder of Method::kToumaGotsman (safe for untrusted input). Every count
// of the header is checked against the limits and the bytes that carry it
// before anything is sized from it; every loop is bounded by a checked count
// (one face per step of the conquest); every index put out is below the
// vertex count.
#include <numeric>

#include "meshseq/connectivity/manifold_cut.h"
#include "meshseq/connectivity/permutation_coder.h"
#include "meshseq/connectivity/tg_coder.h"
#include "meshseq/connectivity/tg_common.h"
#include "meshseq/connectivity/tg_conquest.h"
#include "meshseq/core/byte_io.h"

namespace meshseq::connectivity {
namespace {

struct Header {
  uint64_t flags = 0;
  uint64_t vertices = 0;  // of the closed manifold: with dummies and copies
  uint64_t faces = 0;     // of the closed manifold: with dummy faces
  uint64_t extra_faces = 0;
  uint64_t symbol_bytes = 0;
};

Status read_header(ByteReader& r, const DecodeLimits& limits, Header* h) {
  if (!r.read_varint(&h->flags) || !r.read_varint(&h->vertices) || !r.read_varint(&h->faces) ||
      !r.read_varint(&h->extra_faces) || !r.read_varint(&h->symbol_bytes)) {
    return Truncated("connectivity: Touma-Gotsman header truncated");
  }
  if (h->flags & ~uint64_t{tg::kKnownFlags}) {
    return Unsupported("connectivity: unknown Touma-Gotsman flags {:#x}", h->flags);
  }
  // Dummy faces are at most as many as the corners of real faces.
  if (h->faces > 4 * uint64_t{limits.max_triangles} || h->extra_faces > limits.max_triangles) {
    return LimitExceeded("connectivity: {} + {} faces exceed the decoder limit of {} triangles", h->faces,
                         h->extra_faces, limits.max_triangles);
  }
  if (h->symbol_bytes > r.remaining()) {
    return Truncated("connectivity: symbol stream of {} bytes, {} left", h->symbol_bytes, r.remaining());
  }
  // A closed manifold has an even face count, at most 3/2 vertices per face
  // and none without faces.
  if (h->faces % 2 != 0 || h->vertices > h->faces + h->faces / 2 || (h->faces > 0 && h->vertices < 3)) {
    return Corrupt("connectivity: {} vertices and {} faces cannot form a closed manifold", h->vertices, h->faces);
  }
  if (h->faces + h->extra_faces > (h->symbol_bytes + 1) * tg::kMaxFacesPerByte) {
    return Corrupt("connectivity: {} faces cannot fit in {} bytes", h->faces + h->extra_faces, h->symbol_bytes);
  }
  if (!(h->flags & tg::kHasPermutation) && r.remaining() != h->symbol_bytes) {
    return Corrupt("connectivity: {} trailing bytes", r.remaining() - h->symbol_bytes);
  }
  return {};
}

class TgDecoder {
 public:
  TgDecoder(const Header& h, std::span<const uint8_t> symbols, uint32_t vertex_count, const DecodeLimits& limits)
      : h_(h), dec_(symbols), vertex_count_(vertex_count), limits_(limits) {
    lists_.set_walk_budget(h.faces);
    // Sized from checked counts, and never beyond what the bytes can carry
    // at a realistic rate (vectors grow if a stream is denser).
    const size_t hint = static_cast<size_t>(std::min<uint64_t>(h.faces, (symbols.size() + 1) * 64));
    output_of_order_.reserve(hint / 2 + 3);
    valence_of_order_.reserve(hint / 2 + 3);
    faces_.reserve(hint);
  }

  Status run();
  std::vector<Triangle> take_faces() { return std::move(faces_); }

 private:
  // Reads the record of the next vertex (see TgEncoder::visit); sets its number.
  Status read_vertex(bool may_be_dummy, const tg::ValenceNeighbourhood& hood, uint32_t* order);
  tg::ValenceNeighbourhood neighbourhood() const;
  // Numbers a vertex whose dummy flag and valence are read.
  Status add_vertex(bool ok, bool dummy, uint32_t valence, uint32_t* order);
  uint32_t valence_of(ElementIndex e) const { return valence_of_order_[lists_.vertex(e)]; }
  uint32_t free_of(uint32_t order) const { return valence_of_order_[order] - 2; }
  Status conquer_component();
  Status choice(ConqueredFace* face);
  Status emit(const ConqueredFace& f);
  Status read_extra_faces();
  bool is_dummy(ElementIndex e) const { return output_of_order_[lists_.vertex(e)] == kDummyVertex; }
  Status over_budget() const {
    return LimitExceeded("connectivity: split and merge walks exceed {} steps per face at face {}", kWalkStepsPerFace,
                         faces_done_);
  }
  Status where(std::string_view what) const {
    return Corrupt("connectivity: {} at face {} (symbol byte {})", what, faces_done_, dec_.position());
  }

  const Header& h_;
  entropy::RangeDecoder dec_;
  const uint32_t vertex_count_;
  const DecodeLimits& limits_;
  tg::Models models_;
  ActiveLists lists_;
  std::vector<uint32_t> output_of_order_;  // output vertex of each manifold vertex, kDummyVertex
  std::vector<uint32_t> valence_of_order_;
  uint32_t dummies_left_ = 0;  // in the current component
  uint32_t next_output_ = 0;
  uint64_t faces_done_ = 0;
  uint64_t valence_sum_ = 0;
  std::vector<Triangle> faces_;
};

tg::ValenceNeighbourhood TgDecoder::neighbourhood() const {
  const ElementIndex a = lists_.focus(), b = lists_.next_of(a);
  tg::ValenceNeighbourhood h;
  h.a = valence_of(a);
  h.b = valence_of(b);
  h.p = valence_of(lists_.prev_of(a));
  h.n = valence_of(lists_.next_of(b));
  h.c = valence_of_order_[lists_.across(a)];
  h.boundary = is_dummy(a) || is_dummy(b);
  return h;
}

Status TgDecoder::read_vertex(bool may_be_dummy, const tg::ValenceNeighbourhood& hood, uint32_t* order) {
  if (output_of_order_.size() >= h_.vertices) return where("more vertices than the header's");
  bool dummy = false;
  if (may_be_dummy && dummies_left_ > 0) {
    dummy = dec_.decode(models_.is_dummy);
    dummies_left_ -= dummy;
  }
  uint32_t valence = 0;
  const bool ok =
      dummy ? tg::decode_dummy_valence(dec_, models_, &valence) : models_.valence.decode(dec_, hood, &valence);
  return add_vertex(ok, dummy, valence, order);
}

Status TgDecoder::add_vertex(bool ok, bool dummy, uint32_t valence, uint32_t* order) {
  valence_sum_ += ok ? valence : 0;
  if (!ok || valence_sum_ > 3 * h_.faces) return where("valence beyond the face count");
  uint32_t out = kDummyVertex;
  if (!dummy) {
    if ((h_.flags & tg::kHasCopies) && dec_.decode(models_.is_copy)) {
      uint32_t distance = 0;
      if (!models_.copy_distance.decode(dec_, &distance) || distance >= next_output_) {
        return where("copy of a vertex not yet decoded");
      }
      out = next_output_ - 1 - distance;
    } else {
      if (next_output_ >= vertex_count_) {
        return where(fmt::format("more than the {} vertices of the header", vertex_count_));
      }
      out = next_output_++;
    }
  }
  *order = static_cast<uint32_t>(output_of_order_.size());
  output_of_order_.push_back(out);
  valence_of_order_.push_back(valence);
  return {};
}

Status TgDecoder::emit(const ConqueredFace& f) {
  ++faces_done_;
  const uint32_t a = output_of_order_[lists_.vertex(f.a)];
  const uint32_t x = output_of_order_[lists_.vertex(f.x)];
  const uint32_t b = output_of_order_[lists_.vertex(f.b)];
  if (a == kDummyVertex || x == kDummyVertex || b == kDummyVertex) return {};
  if (faces_.size() + h_.extra_faces >= limits_.max_triangles) {
    return LimitExceeded("connectivity: more than the decoder limit of {} triangles", limits_.max_triangles);
  }
  faces_.push_back({a, x, b});
  return {};
}

Status TgDecoder::choice(ConqueredFace* face) {
  if (dec_.decode(models_.choice_is_add)) {
    uint32_t order = 0;
    const tg::ValenceNeighbourhood hood = neighbourhood();
    MESHSEQ_RETURN_IF_ERROR(read_vertex(!hood.boundary, hood, &order));
    if (!lists_.add(order, free_of(order), face)) return where("add refused");
    return {};
  }
  ElementIndex second;
  uint32_t offset = 0, free_first = 0;
  if (dec_.decode(models_.choice_is_split)) {
    if (!tg::decode_offset(dec_, models_.split_backward, models_.split_distance, lists_.size(), 2, &offset) ||
        !models_.split_free.decode(dec_, &free_first) || !lists_.split(offset, free_first, face, &second)) {
      return lists_.over_budget() ? over_budget() : where("bad split");
    }
    return {};
  }
  uint32_t list = 0;
  if (!models_.merge_list.decode(dec_, &list) || list >= lists_.stack_depth() ||
      !tg::decode_offset(dec_, models_.merge_backward, models_.merge_distance, lists_.stack_size(list), 0, &offset) ||
      !models_.merge_free.decode(dec_, &free_first) || !lists_.merge(list, offset, free_first, face, &second)) {
    return lists_.over_budget() ? over_budget() : where("bad merge");
  }
  return {};
}

Status TgDecoder::conquer_component() {
  uint32_t dummies = 0;
  if ((h_.flags & tg::kHasDummies) &&
      (!models_.loops.decode(dec_, &dummies) || dummies > h_.vertices - output_of_order_.size())) {
    return where("more boundary loops than vertices");
  }
  dummies_left_ = dummies;
  const bool d0 = dummies > 0;
  uint32_t o[3];
  if (d0) {
    uint32_t valence = 0;
    const bool ok = tg::decode_dummy_valence(dec_, models_, &valence);
    if (output_of_order_.size() >= h_.vertices) return where("more vertices than the header's");
    MESHSEQ_RETURN_IF_ERROR(add_vertex(ok, true, valence, &o[0]));
    --dummies_left_;
  } else {
    MESHSEQ_RETURN_IF_ERROR(read_vertex(false, {}, &o[0]));
  }
  MESHSEQ_RETURN_IF_ERROR(read_vertex(false, tg::start_neighbourhood(valence_of_order_[o[0]], 6, d0), &o[1]));
  MESHSEQ_RETURN_IF_ERROR(
      read_vertex(false, tg::start_neighbourhood(valence_of_order_[o[1]], valence_of_order_[o[0]], d0), &o[2]));
  const ElementIndex e0 = lists_.start(o[0], free_of(o[0]), o[1], free_of(o[1]), o[2], free_of(o[2]));
  MESHSEQ_RETURN_IF_ERROR(emit({e0, lists_.next_of(e0), lists_.next_of(lists_.next_of(e0))}));
  while (lists_.active()) {
    if (faces_done_ >= h_.faces) return where("more faces than the header's");
    ConqueredFace face;
    bool ok = true;
    switch (lists_.step()) {
      case ActiveLists::Step::kCloseList:
        ok = lists_.close_list(&face);
        break;
      case ActiveLists::Step::kEarAtFocus:
        ok = lists_.ear_at_focus(&face);
        break;
      case ActiveLists::Step::kEarAtNext:
        ok = lists_.ear_at_next(&face);
        break;
      case ActiveLists::Step::kChoice:
        MESHSEQ_RETURN_IF_ERROR(choice(&face));
        break;
    }
    if (!ok) return where("free edges inconsistent");
    MESHSEQ_RETURN_IF_ERROR(emit(face));
    if (dec_.overrun()) return Truncated("connectivity: symbol stream truncated at face {}", faces_done_);
  }
  if (dummies_left_ != 0) return where("boundary loops missing from a component");
  return {};
}

Status TgDecoder::read_extra_faces() {
  int64_t previous = 0;
  for (uint64_t f = 0; f < h_.extra_faces; ++f) {
    Triangle t;
    for (int k = 0; k < 3; ++k) {
      int32_t delta = 0;
      if (!models_.extra_index[k].decode(dec_, &delta)) return where("bad extra face");
      const int64_t v = previous + delta;
      if (v < 0 || v >= vertex_count_) return where("extra face out of range");
      t[k] = static_cast<uint32_t>(v);
      previous = v;
    }
    if (dec_.overrun()) return Truncated("connectivity: symbol stream truncated in extra face {}", f);
    if (faces_.size() >= limits_.max_triangles) {
      return LimitExceeded("connectivity: more than the decoder limit of {} triangles", limits_.max_triangles);
    }
    faces_.push_back(t);
  }
  return {};
}

Status TgDecoder::run() {
  while (faces_done_ < h_.faces) {
    if (h_.faces - faces_done_ < 2) return where("a component of a single face");
    MESHSEQ_RETURN_IF_ERROR(conquer_component());
  }
  if (output_of_order_.size() != h_.vertices) {
    return Corrupt("connectivity: {} vertices decoded, the header says {}", output_of_order_.size(), h_.vertices);
  }
  MESHSEQ_RETURN_IF_ERROR(read_extra_faces());
  if (dec_.overrun()) return Truncated("connectivity: symbol stream truncated");
  if (!dec_.finished_exactly()) return Corrupt("connectivity: trailing bytes after the last symbol");
  return {};
}

}  // namespace

StatusOr<Decoded> decode_touma_gotsman(std::span<const uint8_t> payload, uint32_t vertex_count,
                                       const DecodeLimits& limits) {
  ByteReader r(payload);
  Header h;
  MESHSEQ_RETURN_IF_ERROR(read_header(r, limits, &h));
  std::span<const uint8_t> symbols;
  (void)r.read_span(static_cast<size_t>(h.symbol_bytes), &symbols);
  TgDecoder decoder(h, symbols, vertex_count, limits);
  MESHSEQ_RETURN_IF_ERROR(decoder.run());

  Decoded out;
  out.connectivity.vertex_count = vertex_count;
  out.connectivity.triangles = decoder.take_faces();
  if (h.flags & tg::kHasPermutation) {
    out.permutation_bytes = r.remaining();
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint32_t> input_of_output, decode_permutation(r.rest(), out.connectivity));
    for (Triangle& t : out.connectivity.triangles) {
      for (uint32_t& v : t) v = input_of_output[v];
    }
    out.traversal_order = std::move(input_of_output);
  } else {
    out.traversal_order.resize(vertex_count);
    std::iota(out.traversal_order.begin(), out.traversal_order.end(), 0u);
  }
  return out;
}

}  // namespace meshseq::connectivity
