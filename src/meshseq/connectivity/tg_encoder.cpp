// Encoder of Method::kToumaGotsman. It runs the decoder's conquest
// (tg_conquest.h) on the closed manifold of manifold_cut.h and, wherever the
// decoder will read a symbol, reads the answer off the corner table. Each
// list element carries a "gate": the corner, in the unconquered face across
// its outgoing list edge, at that face's third vertex.
#include <array>

#include "meshseq/connectivity/manifold_cut.h"
#include "meshseq/connectivity/permutation_coder.h"
#include "meshseq/connectivity/tg_coder.h"
#include "meshseq/connectivity/tg_common.h"
#include "meshseq/connectivity/tg_conquest.h"
#include "meshseq/core/byte_io.h"

namespace meshseq::connectivity {
namespace {

constexpr uint32_t kUnset = 0xFFFFFFFFu;

class TgEncoder {
 public:
  TgEncoder(const ClosedManifold& m, const Connectivity& input, uint32_t flags)
      : m_(m),
        t_(m.table),
        input_(input),
        flags_(flags),
        conquered_(t_.face_count(), 0),
        order_(t_.vertex_count(), kUnset),
        owner_(t_.corner_count()),
        output_of_input_(input.vertex_count, kUnset) {
    vertex_of_order_.reserve(t_.vertex_count());
    output_of_order_.reserve(t_.vertex_count());
    input_of_output_.reserve(input.vertex_count);
    decoded_faces_.reserve(input.triangles.size());
  }

  Status run();

  std::vector<uint8_t> take_symbols() { return rc_.finish(); }
  const std::vector<uint32_t>& input_of_output() const { return input_of_output_; }
  const std::vector<Triangle>& decoded_faces() const { return decoded_faces_; }
  const TgStats& stats() const { return stats_; }
  uint64_t walk_steps() const { return lists_.walk_steps(); }

 private:
  bool is_dummy(VertexIndex v) const { return m_.input_vertex[v] == kDummyVertex; }
  VertexIndex vertex_of(ElementIndex e) const { return vertex_of_order_[lists_.vertex(e)]; }
  // Codes the record of vertex v at its first visit: a dummy flag while the
  // component has dummies left and v may be one, its valence, and for a
  // further fan of an input vertex which one.
  void visit(VertexIndex v, bool may_be_dummy, const tg::ValenceNeighbourhood& hood);
  uint32_t valence_of(ElementIndex e) const { return m_.valence[vertex_of(e)]; }
  // The context of a vertex added across the focus' list edge.
  tg::ValenceNeighbourhood neighbourhood() const;
  // Face numbers by component, each component's dummy count and the corner
  // at the dummy of its first dummy face.
  void find_components();
  Status conquer_component(CornerIndex start, uint32_t dummies);
  Status choice(ElementIndex a, CornerIndex c, ConqueredFace* face);
  Status wedge_element(CornerIndex c, ElementIndex* element, uint32_t* free_first) const;
  // Forward offset of `e` from the focus on the current list, or kUnset.
  uint32_t offset_in_current(ElementIndex e);
  Status over_budget() const;
  void set_gate(ElementIndex e, CornerIndex g);
  void emit(const ConqueredFace& f);
  void code_extra_faces();

  const ClosedManifold& m_;
  const CornerTable& t_;
  const Connectivity& input_;
  const uint32_t flags_;
  ActiveLists lists_;
  entropy::RangeEncoder rc_;
  tg::Models models_;
  IndexVector<FaceIndex, uint8_t> conquered_;
  IndexVector<VertexIndex, uint32_t> order_;  // the decoder's number of each vertex
  std::vector<VertexIndex> vertex_of_order_;
  std::vector<uint32_t> output_of_order_;  // output vertex, kDummyVertex for dummies
  IndexVector<ElementIndex, CornerIndex> gate_;
  IndexVector<CornerIndex, ElementIndex> owner_;  // element whose gate a corner is
  std::vector<uint32_t> output_of_input_;
  std::vector<uint32_t> input_of_output_;
  std::vector<Triangle> decoded_faces_;  // exactly what the decoder will output
  uint32_t dummies_left_ = 0;            // in the current component
  std::vector<uint32_t> component_of_face_;
  std::vector<uint32_t> component_dummies_;
  std::vector<CornerIndex> component_start_;
  TgStats stats_;
};

tg::ValenceNeighbourhood TgEncoder::neighbourhood() const {
  const ElementIndex a = lists_.focus(), b = lists_.next_of(a);
  tg::ValenceNeighbourhood h;
  h.a = valence_of(a);
  h.b = valence_of(b);
  h.p = valence_of(lists_.prev_of(a));
  h.n = valence_of(lists_.next_of(b));
  h.c = m_.valence[vertex_of_order_[lists_.across(a)]];
  h.boundary = is_dummy(vertex_of(a)) || is_dummy(vertex_of(b));
  return h;
}

void TgEncoder::visit(VertexIndex v, bool may_be_dummy, const tg::ValenceNeighbourhood& hood) {
  order_[v] = static_cast<uint32_t>(vertex_of_order_.size());
  vertex_of_order_.push_back(v);
  const bool dummy = is_dummy(v);
  if (may_be_dummy && dummies_left_ > 0) {
    rc_.encode(models_.is_dummy, dummy);
    dummies_left_ -= dummy;
  }
  const uint32_t valence = m_.valence[v];
  if (dummy) {
    tg::encode_dummy_valence(rc_, models_, valence);
    output_of_order_.push_back(kDummyVertex);
    return;
  }
  models_.valence.encode(rc_, hood, valence);
  const uint32_t iv = m_.input_vertex[v];
  uint32_t out = output_of_input_[iv];
  if (out == kUnset) {
    out = static_cast<uint32_t>(input_of_output_.size());
    output_of_input_[iv] = out;
    input_of_output_.push_back(iv);
    if (flags_ & tg::kHasCopies) rc_.encode(models_.is_copy, 0);
  } else {
    // A further fan of a non-manifold vertex: name the earlier one.
    rc_.encode(models_.is_copy, 1);
    models_.copy_distance.encode(rc_, static_cast<uint32_t>(input_of_output_.size() - 1 - out));
  }
  output_of_order_.push_back(out);
}

void TgEncoder::set_gate(ElementIndex e, CornerIndex g) {
  if (e.value() >= gate_.size()) gate_.resize(e.value() + 1);
  gate_[e] = g;
  owner_[g] = e;
}

void TgEncoder::emit(const ConqueredFace& f) {
  const uint32_t a = output_of_order_[lists_.vertex(f.a)];
  const uint32_t x = output_of_order_[lists_.vertex(f.x)];
  const uint32_t b = output_of_order_[lists_.vertex(f.b)];
  if (a == kDummyVertex || x == kDummyVertex || b == kDummyVertex) return;
  decoded_faces_.push_back({a, x, b});
}

Status TgEncoder::wedge_element(CornerIndex c, ElementIndex* element, uint32_t* free_first) const {
  // Swing around x = vertex(c) from the face of c, across the half-edges
  // into x (the first is a -> x), to the last unconquered face of x's
  // wedge: its half-edge into x is the twin of the list edge x -> nx, whose
  // gate names the element. The edges crossed on the way, but the first,
  // are the free edges that stay between a -> x and x -> nx.
  const VertexIndex x = t_.vertex(c);
  CornerIndex k = c;
  uint32_t crossings = 0;
  for (;;) {
    const CornerIndex o = t_.opposite(next(k));
    if (conquered_[face_of(o)]) break;
    k = next(o);
    if (++crossings > m_.valence[x]) return Internal("connectivity: wedge of vertex {} does not end", x.value());
  }
  const ElementIndex e = owner_[next(k)];
  if (crossings == 0 || !e.valid() || gate_[e] != next(k) || vertex_of(e) != x) {
    return Internal("connectivity: no list element for the wedge of vertex {}", x.value());
  }
  *element = e;
  *free_first = crossings - 1;
  return {};
}

uint32_t TgEncoder::offset_in_current(ElementIndex e) {
  const uint32_t size = lists_.size();
  ElementIndex fwd = lists_.focus(), back = lists_.focus();
  for (uint32_t i = 1; i <= size / 2; ++i) {
    fwd = lists_.next_of(fwd);
    back = lists_.prev_of(back);
    if (fwd == e || back == e) {
      lists_.charge(i);
      return fwd == e ? i : size - i;
    }
  }
  lists_.charge(size / 2);
  return kUnset;
}

Status TgEncoder::over_budget() const {
  return LimitExceeded("connectivity: split and merge walks exceed {} steps per face", kWalkStepsPerFace);
}

Status TgEncoder::choice(ElementIndex a, CornerIndex c, ConqueredFace* face) {
  const VertexIndex x = t_.vertex(c);
  if (order_[x] == kUnset) {
    rc_.encode(models_.choice_is_add, 1);
    const tg::ValenceNeighbourhood hood = neighbourhood();
    visit(x, !hood.boundary, hood);
    if (!lists_.add(order_[x], m_.valence[x] - 2, face)) return Internal("connectivity: add refused");
    set_gate(a, t_.opposite(next(c)));
    set_gate(face->x, t_.opposite(prev(c)));
    ++stats_.adds;
    return {};
  }
  rc_.encode(models_.choice_is_add, 0);
  ElementIndex ex;
  uint32_t free_first = 0;
  MESHSEQ_RETURN_IF_ERROR(wedge_element(c, &ex, &free_first));
  ElementIndex second;
  const uint32_t offset = offset_in_current(ex);
  if (offset != kUnset) {
    rc_.encode(models_.choice_is_split, 1);
    tg::encode_offset(rc_, models_.split_backward, models_.split_distance, offset, lists_.size(), 2);
    models_.split_free.encode(rc_, free_first);
    if (!lists_.split(offset, free_first, face, &second)) {
      return lists_.over_budget() ? over_budget() : Internal("connectivity: split refused");
    }
    ++stats_.splits;
  } else {
    rc_.encode(models_.choice_is_split, 0);
    size_t list = 0;
    uint32_t off = kUnset;
    for (; list < lists_.stack_depth() && off == kUnset; ++list) {
      ElementIndex e = lists_.stack_focus(list);
      for (uint32_t i = 0; i < lists_.stack_size(list); ++i, e = lists_.next_of(e)) {
        if (e == ex) {
          off = i;
          break;
        }
      }
      lists_.charge(off == kUnset ? lists_.stack_size(list) : off);
    }
    if (off == kUnset) return Internal("connectivity: element of vertex {} on no list", x.value());
    --list;
    models_.merge_list.encode(rc_, static_cast<uint32_t>(list));
    tg::encode_offset(rc_, models_.merge_backward, models_.merge_distance, off, lists_.stack_size(list), 0);
    models_.merge_free.encode(rc_, free_first);
    if (!lists_.merge(list, off, free_first, face, &second)) {
      return lists_.over_budget() ? over_budget() : Internal("connectivity: merge refused");
    }
    ++stats_.merges;
  }
  set_gate(a, t_.opposite(next(c)));
  set_gate(second, t_.opposite(prev(c)));
  return {};
}

void TgEncoder::find_components() {
  component_of_face_.assign(t_.face_count(), kUnset);
  std::vector<uint32_t> stack;
  for (uint32_t f = 0; f < t_.face_count(); ++f) {
    if (component_of_face_[f] != kUnset) continue;
    const uint32_t id = static_cast<uint32_t>(component_dummies_.size());
    component_dummies_.push_back(0);
    component_start_.push_back(first_corner(FaceIndex(f)));
    component_of_face_[f] = id;
    stack.assign(1, f);
    while (!stack.empty()) {
      const uint32_t g = stack.back();
      stack.pop_back();
      for (uint32_t k = 0; k < 3; ++k) {
        const CornerIndex c(3 * g + k);
        const uint32_t h = face_of(t_.opposite(c)).value();
        if (component_of_face_[h] == kUnset) {
          component_of_face_[h] = id;
          stack.push_back(h);
        }
      }
    }
  }
  // Dummy faces come after the real ones and each dummy's faces together:
  // the first face of each dummy names it; the first dummy of a component
  // starts it.
  for (uint32_t f = static_cast<uint32_t>(m_.real_face_count); f < t_.face_count(); ++f) {
    const CornerIndex d(3 * f + 2);  // dummy faces are (b, a, D)
    const uint32_t id = component_of_face_[f];
    if (f > m_.real_face_count && t_.vertex(d) == t_.vertex(CornerIndex(3 * f - 1))) continue;
    if (component_dummies_[id]++ == 0) component_start_[id] = d;
  }
}

Status TgEncoder::conquer_component(CornerIndex start, uint32_t dummies) {
  ++stats_.components;
  const CornerIndex c0 = start, c1 = next(c0), c2 = next(c1);
  const VertexIndex v0 = t_.vertex(c0), v1 = t_.vertex(c1), v2 = t_.vertex(c2);
  const FaceIndex f = face_of(start);
  // The number of boundary loops, then (when there are any) the first is
  // the start vertex: its neighbours cannot be dummies.
  if (flags_ & tg::kHasDummies) models_.loops.encode(rc_, dummies);
  dummies_left_ = dummies;
  const bool d0 = dummies > 0;
  if (d0 != is_dummy(v0)) return Internal("connectivity: component does not start at its dummy");
  if (d0) {
    order_[v0] = static_cast<uint32_t>(vertex_of_order_.size());
    vertex_of_order_.push_back(v0);
    output_of_order_.push_back(kDummyVertex);
    tg::encode_dummy_valence(rc_, models_, m_.valence[v0]);
    --dummies_left_;
  } else {
    visit(v0, false, {});
  }
  visit(v1, false, tg::start_neighbourhood(m_.valence[v0], 6, d0));
  visit(v2, false, tg::start_neighbourhood(m_.valence[v1], m_.valence[v0], d0));
  const ElementIndex e0 =
      lists_.start(order_[v0], m_.valence[v0] - 2, order_[v1], m_.valence[v1] - 2, order_[v2], m_.valence[v2] - 2);
  const ElementIndex e1 = lists_.next_of(e0), e2 = lists_.next_of(e1);
  conquered_[f] = 1;
  emit({e0, e1, e2});
  set_gate(e0, t_.opposite(c2));
  set_gate(e1, t_.opposite(c0));
  set_gate(e2, t_.opposite(c1));
  while (lists_.active()) {
    const ElementIndex a = lists_.focus();
    const CornerIndex c = gate_[a];
    const FaceIndex tf = face_of(c);
    if (conquered_[tf]) return Internal("connectivity: face {} conquered twice", tf.value());
    ConqueredFace face;
    switch (lists_.step()) {
      case ActiveLists::Step::kCloseList:
        if (t_.vertex(c) != vertex_of(lists_.prev_of(a)) || !lists_.close_list(&face)) {
          return Internal("connectivity: list does not close at face {}", tf.value());
        }
        break;
      case ActiveLists::Step::kEarAtFocus: {
        const ElementIndex p = lists_.prev_of(a);
        if (t_.vertex(c) != vertex_of(p) || !lists_.ear_at_focus(&face)) {
          return Internal("connectivity: ear at the focus is not face {}", tf.value());
        }
        set_gate(p, t_.opposite(prev(c)));
        break;
      }
      case ActiveLists::Step::kEarAtNext: {
        const ElementIndex nn = lists_.next_of(lists_.next_of(a));
        if (t_.vertex(c) != vertex_of(nn) || !lists_.ear_at_next(&face)) {
          return Internal("connectivity: ear after the focus is not face {}", tf.value());
        }
        set_gate(a, t_.opposite(next(c)));
        break;
      }
      case ActiveLists::Step::kChoice:
        MESHSEQ_RETURN_IF_ERROR(choice(a, c, &face));
        break;
    }
    conquered_[tf] = 1;
    emit(face);
  }
  return {};
}

void TgEncoder::code_extra_faces() {
  int64_t previous = 0;
  for (uint32_t f : m_.extra_faces) {
    Triangle out;
    for (int k = 0; k < 3; ++k) {
      out[k] = output_of_input_[input_.triangles[f][k]];
      models_.extra_index[k].encode(rc_, static_cast<int32_t>(int64_t{out[k]} - previous));
      previous = out[k];
    }
    decoded_faces_.push_back(out);
  }
}

Status TgEncoder::run() {
  lists_.set_walk_budget(t_.face_count());
  find_components();
  for (uint32_t id = 0; id < component_start_.size(); ++id) {
    MESHSEQ_RETURN_IF_ERROR(conquer_component(component_start_[id], component_dummies_[id]));
    if (dummies_left_ != 0) return Internal("connectivity: component {} left dummies", id);
  }
  if (vertex_of_order_.size() != t_.vertex_count()) {
    return Internal("connectivity: {} of {} vertices visited", vertex_of_order_.size(), t_.vertex_count());
  }
  // Vertices in no manifold face come last, in input order.
  for (uint32_t iv = 0; iv < input_.vertex_count; ++iv) {
    if (output_of_input_[iv] != kUnset) continue;
    output_of_input_[iv] = static_cast<uint32_t>(input_of_output_.size());
    input_of_output_.push_back(iv);
    ++stats_.isolated_vertices;
  }
  code_extra_faces();
  return {};
}

}  // namespace

StatusOr<Encoded> encode_touma_gotsman(const Connectivity& c, bool keep_vertex_order, TgStats* stats) {
  MESHSEQ_ASSIGN_OR_RETURN(const ClosedManifold m, cut_into_closed_manifold(c));
  uint32_t flags = 0;
  if (m.dummy_vertices > 0) flags |= tg::kHasDummies;
  if (m.copied_vertices > 0) flags |= tg::kHasCopies;
  if (keep_vertex_order) flags |= tg::kHasPermutation;
  TgEncoder encoder(m, c, flags);
  MESHSEQ_RETURN_IF_ERROR(encoder.run());
  const std::vector<uint8_t> symbols = encoder.take_symbols();

  ByteWriter w;
  w.write_le<uint8_t>(static_cast<uint8_t>(Method::kToumaGotsman));
  w.write_varint(flags);
  w.write_varint(m.table.vertex_count());
  w.write_varint(m.table.face_count());
  w.write_varint(m.extra_faces.size());
  w.write_varint(symbols.size());
  const size_t header_bytes = w.size();
  w.write_bytes(symbols);

  Encoded out;
  out.symbol_bytes = w.size();
  if (keep_vertex_order) {
    const Connectivity decoded{c.vertex_count, encoder.decoded_faces()};
    w.write_bytes(encode_permutation(encoder.input_of_output(), decoded));
  } else {
    out.decoded_to_input = encoder.input_of_output();
  }
  out.permutation_bytes = w.size() - out.symbol_bytes;
  out.bytes = std::move(w.bytes());
  if (stats) {
    *stats = encoder.stats();
    stats->dummy_vertices = m.dummy_vertices;
    stats->copied_vertices = m.copied_vertices;
    stats->extra_faces = m.extra_faces.size();
    stats->cut_half_edges = m.cut_half_edges;
    stats->walk_steps = encoder.walk_steps();
    stats->header_bytes = header_bytes;
    stats->symbol_bytes = symbols.size();
    stats->permutation_bytes = out.permutation_bytes;
  }
  return out;
}

}  // namespace meshseq::connectivity
