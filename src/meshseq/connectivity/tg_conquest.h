// The Touma-Gotsman conquest: active lists, shared by encoder and decoder.
//
// The conquered region of a closed oriented manifold is bounded by cycles of
// vertices, the active lists. Each occurrence of a vertex on a list (an
// "element") knows how many of its edges are still free: edges strictly
// inside its wedge, the unconquered fan between its two list edges. A list
// edge a -> b is a half-edge of a conquered face; the unconquered face across
// it is (a, x, b) in the mesh's orientation.
//
// Both sides run the same deterministic machine. At each step the focus a
// and its successor b decide:
//   free(a) == 0 and free(b) == 0  the list is the triangle (a, c, b): close
//                                  it and resume the list on top of the stack;
//   free(a) == 0                   ear at a: x is a's predecessor; a leaves;
//   free(b) == 0                   ear at b: x is b's successor; b leaves;
//   otherwise                      a coded choice: x is a new vertex ("add
//                                  <valence>"), another element of this list
//                                  ("split <offset>": the list splits in two),
//                                  or of a list on the stack ("merge": a
//                                  handle joins two lists).
// Implicit steps cost no bits; only the valence of each vertex and the rare
// splits and merges do. A split or merge vertex x gets two elements; its
// free edges are shared between them and the encoder sends how.
//
// Every operation checks what a corrupt stream could break and returns false
// rather than assume it; no operation walks further than a list's size.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "meshseq/connectivity/strong_index.h"

namespace meshseq::connectivity {

// Elements each side of the old focus searched for the next one.
inline constexpr uint32_t kFocusWindow = 8;
inline constexpr uint64_t kWalkStepsPerFace = 64;
inline constexpr uint64_t kWalkSlack = 1u << 16;

struct ElementTag;
using ElementIndex = StrongIndex<ElementTag>;

// A conquered face, in its orientation: a -> x -> b.
struct ConqueredFace {
  ElementIndex a, x, b;
};

class ActiveLists {
 public:
  enum class Step { kCloseList, kEarAtFocus, kEarAtNext, kChoice };

  // Starts a component with the face (v0, v1, v2): the list v0 -> v1 -> v2,
  // focus v0. Returns the element of v0 (v1, v2 follow it).
  ElementIndex start(uint32_t v0, uint32_t free0, uint32_t v1, uint32_t free1, uint32_t v2, uint32_t free2);
  // True while the component has an unfinished list.
  bool active() const { return focus_.valid(); }
  Step step() const;

  ElementIndex focus() const { return focus_; }
  uint32_t size() const { return size_; }
  ElementIndex next_of(ElementIndex e) const { return next_[e]; }
  ElementIndex prev_of(ElementIndex e) const { return prev_[e]; }
  uint32_t vertex(ElementIndex e) const { return vertex_[e]; }
  uint32_t free_edges(ElementIndex e) const { return free_[e]; }
  // The third vertex of the conquered face on e's outgoing list edge.
  uint32_t across(ElementIndex e) const { return across_[e]; }
  size_t element_count() const { return vertex_.size(); }

  // The stack of suspended lists; index 0 is the top.
  size_t stack_depth() const { return stack_.size(); }
  ElementIndex stack_focus(size_t from_top) const { return stack_[stack_.size() - 1 - from_top].focus; }
  uint32_t stack_size(size_t from_top) const { return stack_[stack_.size() - 1 - from_top].size; }

  // `steps` elements forward (or backward) from e.
  ElementIndex walk(ElementIndex e, uint32_t steps, bool backward) const;

  // Split and merge walk along lists; a corrupt stream could make them walk
  // far at every step. Both sides charge those walks to a budget
  // proportional to the face count (kWalkStepsPerFace, far above what real
  // meshes need) and fail once it is spent, so decoding stays linear.
  void set_walk_budget(uint64_t faces) { walk_budget_ = kWalkStepsPerFace * faces + kWalkSlack; }
  bool charge(uint64_t steps) {
    walk_steps_ += steps;
    return walk_steps_ <= walk_budget_;
  }
  bool over_budget() const { return walk_steps_ > walk_budget_; }
  uint64_t walk_steps() const { return walk_steps_; }
  // The element `offset` forward of `from` on its list of `size` elements,
  // walking the shorter way round.
  ElementIndex locate(ElementIndex from, uint32_t offset, uint32_t size) const;

  // The implicit steps. Each returns false when the state contradicts the
  // step (only a corrupt stream can cause that).
  bool close_list(ConqueredFace* face);
  bool ear_at_focus(ConqueredFace* face);
  bool ear_at_next(ConqueredFace* face);
  // The coded steps. split: x is `offset` (2 .. size-1) elements forward of
  // the focus. merge: x is `offset` (0 .. size-1) elements forward of the
  // focus of the list `from_top` on the stack. `free_first` is the number of
  // x's free edges that stay with the element after the focus (a -> x).
  bool add(uint32_t vertex, uint32_t free, ConqueredFace* face);
  bool split(uint32_t offset, uint32_t free_first, ConqueredFace* face, ElementIndex* second);
  bool merge(size_t from_top, uint32_t offset, uint32_t free_first, ConqueredFace* face, ElementIndex* second);

 private:
  struct List {
    ElementIndex focus;
    uint32_t size;
  };
  ElementIndex new_element(uint32_t vertex, uint32_t free);
  // Shared by add/split/merge: conquers (a, x, b) for the focus a.
  bool take_choice_edges();
  // Shared by split/merge: the face (focus a, x, a's successor), x's copy
  // returned (see the definition).
  ElementIndex cut_at(ElementIndex a, ElementIndex x, uint32_t free_first);
  void pop_list();

  IndexVector<ElementIndex, uint32_t> vertex_;
  IndexVector<ElementIndex, uint32_t> free_;
  IndexVector<ElementIndex, uint32_t> across_;
  IndexVector<ElementIndex, ElementIndex> next_;
  IndexVector<ElementIndex, ElementIndex> prev_;
  std::vector<List> stack_;
  ElementIndex focus_;
  uint32_t size_ = 0;
  uint64_t walk_budget_ = ~uint64_t{0};
  uint64_t walk_steps_ = 0;
};

}  // namespace meshseq::connectivity
