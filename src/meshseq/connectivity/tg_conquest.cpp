#include "meshseq/connectivity/tg_conquest.h"

#include <algorithm>

namespace meshseq::connectivity {

ElementIndex ActiveLists::new_element(uint32_t vertex, uint32_t free) {
  const ElementIndex e = vertex_.push_back(vertex);
  free_.push_back(free);
  across_.push_back(0);
  next_.push_back(ElementIndex());
  prev_.push_back(ElementIndex());
  return e;
}

ElementIndex ActiveLists::start(uint32_t v0, uint32_t free0, uint32_t v1, uint32_t free1, uint32_t v2, uint32_t free2) {
  const ElementIndex e0 = new_element(v0, free0);
  const ElementIndex e1 = new_element(v1, free1);
  const ElementIndex e2 = new_element(v2, free2);
  next_[e0] = e1;
  next_[e1] = e2;
  next_[e2] = e0;
  prev_[e0] = e2;
  prev_[e1] = e0;
  prev_[e2] = e1;
  across_[e0] = v2;
  across_[e1] = v0;
  across_[e2] = v1;
  stack_.clear();
  focus_ = e0;
  size_ = 3;
  return e0;
}

ActiveLists::Step ActiveLists::step() const {
  const bool a_full = free_[focus_] == 0;
  const bool b_full = free_[next_[focus_]] == 0;
  if (a_full && b_full) return Step::kCloseList;
  if (a_full) return Step::kEarAtFocus;
  if (b_full) return Step::kEarAtNext;
  return Step::kChoice;
}

ElementIndex ActiveLists::walk(ElementIndex e, uint32_t steps, bool backward) const {
  for (uint32_t i = 0; i < steps; ++i) e = backward ? prev_[e] : next_[e];
  return e;
}

ElementIndex ActiveLists::locate(ElementIndex from, uint32_t offset, uint32_t size) const {
  return offset <= size / 2 ? walk(from, offset, false) : walk(from, size - offset, true);
}

void ActiveLists::pop_list() {
  if (stack_.empty()) {
    focus_ = ElementIndex();
    size_ = 0;
    return;
  }
  focus_ = stack_.back().focus;
  size_ = stack_.back().size;
  stack_.pop_back();
}

bool ActiveLists::close_list(ConqueredFace* face) {
  const ElementIndex a = focus_, b = next_[a], c = next_[b];
  if (size_ != 3 || free_[a] != 0 || free_[b] != 0 || free_[c] != 0) return false;
  *face = {a, c, b};
  pop_list();
  return true;
}

bool ActiveLists::ear_at_focus(ConqueredFace* face) {
  const ElementIndex a = focus_, b = next_[a], p = prev_[a];
  if (size_ < 3 || free_[p] == 0 || free_[b] == 0) return false;
  *face = {a, p, b};
  --free_[p];
  --free_[b];
  next_[p] = b;
  prev_[b] = p;
  across_[p] = vertex_[a];
  --size_;
  // The next focus: the element with the fewest free edges (Alliez and
  // Desbrun's rule, which avoids most splits) among those near the old one;
  // on real meshes a window of 8 each side does as well as the whole list
  // and keeps this O(1). Ties go to the predecessor p, then to the nearest
  // (backwards first): the conquest spirals against the direction in which
  // new vertices are inserted.
  ElementIndex best = p, back = p, fwd = p;
  for (uint32_t i = 1; i <= kFocusWindow && 2 * i < size_; ++i) {
    back = prev_[back];
    fwd = next_[fwd];
    if (free_[back] < free_[best]) best = back;
    if (free_[fwd] < free_[best]) best = fwd;
  }
  focus_ = best;
  return true;
}

bool ActiveLists::ear_at_next(ConqueredFace* face) {
  const ElementIndex a = focus_, b = next_[a], nn = next_[b];
  if (size_ < 3 || free_[a] == 0 || free_[nn] == 0) return false;
  *face = {a, nn, b};
  --free_[a];
  --free_[nn];
  next_[a] = nn;
  prev_[nn] = a;
  across_[a] = vertex_[b];
  --size_;
  return true;
}

bool ActiveLists::take_choice_edges() {
  const ElementIndex a = focus_, b = next_[a];
  if (free_[a] == 0 || free_[b] == 0) return false;
  --free_[a];
  --free_[b];
  return true;
}

bool ActiveLists::add(uint32_t vertex, uint32_t free, ConqueredFace* face) {
  if (!take_choice_edges()) return false;
  const ElementIndex a = focus_, b = next_[a];
  const ElementIndex x = new_element(vertex, free);
  next_[a] = x;
  prev_[x] = a;
  next_[x] = b;
  prev_[b] = x;
  across_[a] = vertex_[b];
  across_[x] = vertex_[a];
  ++size_;
  *face = {a, x, b};
  return true;
}

ElementIndex ActiveLists::cut_at(ElementIndex a, ElementIndex x, uint32_t free_first) {
  // The face (a, x, b) with b = a's successor: x's wedge loses the edges x-a
  // and x-b and splits in two, x keeping free_first free edges and its copy
  // x2 the rest; a links to x, x's old predecessor to x2, x2 to b.
  const ElementIndex b = next_[a];
  const ElementIndex px = prev_[x];
  const ElementIndex x2 = new_element(vertex_[x], free_[x] - 2 - free_first);
  free_[x] = free_first;
  next_[a] = x;
  prev_[x] = a;
  next_[px] = x2;
  prev_[x2] = px;
  next_[x2] = b;
  prev_[b] = x2;
  across_[a] = vertex_[b];
  across_[x2] = vertex_[a];
  return x2;
}

bool ActiveLists::split(uint32_t offset, uint32_t free_first, ConqueredFace* face, ElementIndex* second) {
  if (offset < 2 || offset >= size_ || !charge(std::min(offset, size_ - offset))) return false;
  const ElementIndex a = focus_, b = next_[a];
  const ElementIndex x = locate(a, offset, size_);
  // x's wedge loses the two edges x-a and x-b and splits in two.
  if (free_[x] < 2 || free_first > free_[x] - 2) return false;
  if (!take_choice_edges()) return false;
  // This list: a -> x -> (x's old successor) ... -> a; the new one:
  // x2 -> b -> ... -> (x's old predecessor) -> x2.
  const ElementIndex x2 = cut_at(a, x, free_first);
  stack_.push_back({x2, offset});
  size_ = size_ - offset + 1;
  *face = {a, x, b};
  *second = x2;
  return true;
}

bool ActiveLists::merge(size_t from_top, uint32_t offset, uint32_t free_first, ConqueredFace* face,
                        ElementIndex* second) {
  if (from_top >= stack_.size()) return false;
  const size_t index = stack_.size() - 1 - from_top;
  const List other = stack_[index];
  if (offset >= other.size || !charge(std::min(offset, other.size - offset) + from_top)) return false;
  const ElementIndex a = focus_, b = next_[a];
  const ElementIndex x = locate(other.focus, offset, other.size);
  if (free_[x] < 2 || free_first > free_[x] - 2) return false;
  if (!take_choice_edges()) return false;
  // a -> x -> (the other list from x's successor round to x's predecessor)
  //   -> x2 -> b -> ... -> a.
  const ElementIndex x2 = cut_at(a, x, free_first);
  size_ += other.size + 1;
  stack_.erase(stack_.begin() + static_cast<ptrdiff_t>(index));
  *face = {a, x, b};
  *second = x2;
  return true;
}

}  // namespace meshseq::connectivity
