#include "meshseq/core/sequence.h"

#include <algorithm>
#include <cstring>
#include <optional>

#if !defined(__EMSCRIPTEN__)
#include <condition_variable>
#include <mutex>
#include <thread>
#endif

namespace meshseq {

Status validate_connectivity(const Connectivity& c) {
  for (size_t f = 0; f < c.triangles.size(); ++f) {
    for (uint32_t v : c.triangles[f]) {
      if (v >= c.vertex_count) {
        return Corrupt("face {} references vertex {} but there are {} vertices", f + 1, static_cast<uint64_t>(v) + 1,
                       c.vertex_count);
      }
    }
  }
  return {};
}

namespace {

Triangle rotated_to_smallest(const Triangle& t) {
  int k = 0;
  if (t[1] < t[k]) k = 1;
  if (t[2] < t[k]) k = 2;
  return {t[k], t[(k + 1) % 3], t[(k + 2) % 3]};
}

std::vector<Triangle> face_multiset(const std::vector<Triangle>& faces) {
  std::vector<Triangle> out;
  out.reserve(faces.size());
  for (const Triangle& t : faces) out.push_back(rotated_to_smallest(t));
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

bool same_faces(const Connectivity& a, const Connectivity& b) {
  return a.vertex_count == b.vertex_count && a.triangles.size() == b.triangles.size() &&
         face_multiset(a.triangles) == face_multiset(b.triangles);
}

namespace {

class MemorySource final : public FrameSource {
 public:
  explicit MemorySource(const Sequence& s) : s_(s) {}
  const SequenceInfo& info() const override { return s_.info; }
  const Connectivity* connectivity() const override { return s_.has_connectivity ? &s_.connectivity : nullptr; }
  Status read_frame(uint32_t index, std::span<float> xyz) override {
    if (index >= s_.info.frame_count || xyz.size() != s_.info.floats_per_frame()) {
      return InvalidArgument("frame {} of {} requested", index, s_.info.frame_count);
    }
    auto f = s_.frame(index);
    std::copy(f.begin(), f.end(), xyz.begin());
    return {};
  }

 private:
  const Sequence& s_;
};

}  // namespace

std::unique_ptr<FrameSource> make_memory_source(const Sequence& sequence) {
  return std::make_unique<MemorySource>(sequence);
}

StatusOr<Sequence> read_all(FrameSource& source) {
  return no_throw("read_all", [&]() -> StatusOr<Sequence> {
    Sequence s;
    s.info = source.info();
    if (const Connectivity* c = source.connectivity()) {
      s.connectivity = *c;
    } else {
      s.has_connectivity = false;
      s.connectivity.vertex_count = s.info.vertex_count;
    }
    const size_t per_frame = s.info.floats_per_frame();
    // Sources have checked their counts against their file sizes, so this
    // allocation is bounded by the input.
    s.positions.resize(per_frame * s.info.frame_count);
    for (uint32_t k = 0; k < s.info.frame_count; ++k) {
      MESHSEQ_RETURN_IF_ERROR(source.read_frame(k, s.frame(k)));
    }
    return s;
  });
}

namespace {

// A source of blocks (the decoder, which decodes the next block on its own
// threads meanwhile): its frames are written from its buffer. nullopt when
// the source has no blocks.
std::optional<Status> copy_blocks(FrameSource& source, FrameSink& sink) {
  const size_t floats = source.info().floats_per_frame();
  const uint32_t count = source.info().frame_count;
  if (count == 0 || floats == 0) return std::nullopt;
  uint32_t first = 0;
  MESHSEQ_ASSIGN_OR_RETURN(std::span<const float> block, source.read_block(0, &first));
  if (block.empty()) return std::nullopt;
  for (uint32_t k = 0; k < count;) {
    if (k > 0) {
      MESHSEQ_ASSIGN_OR_RETURN(block, source.read_block(k, &first));
    }
    if (first != k || block.empty() || block.size() % floats != 0) {
      return Internal("copy_frames: block of frame {} starts at {}", k, first);
    }
    for (size_t at = 0; at < block.size() && k < count; at += floats, ++k) {
      MESHSEQ_RETURN_IF_ERROR(sink.write_frame(block.subspan(at, floats)));
    }
  }
  return sink.finish();
}

#if !defined(__EMSCRIPTEN__)
// With a second core, frames are read (decoded) on one thread and written on
// this one, through a ring of at most 64 frames or 32 MB, so memory stays
// independent of the sequence's length. nullopt without a second core or
// when no thread can be had.
std::optional<Status> copy_through_ring(FrameSource& source, FrameSink& sink) {
  const uint32_t count = source.info().frame_count;
  const size_t stride = source.info().floats_per_frame();
  if (count <= 1 || stride == 0 || std::thread::hardware_concurrency() <= 1) return std::nullopt;
  const size_t slots = std::clamp<size_t>((size_t{32} << 20) / (stride * sizeof(float)), 2, 64);
  // Each side wakes the other once per `batch` frames, not per frame
  // (a wake-up costs both threads a system call and a context switch).
  const uint32_t batch = static_cast<uint32_t>(std::max<size_t>(1, slots / 4));
  std::vector<std::vector<float>> ring(slots, std::vector<float>(stride));
  std::mutex mutex;
  std::condition_variable changed;
  uint32_t produced = 0, consumed = 0;
  bool stop = false, producer_waiting = false, consumer_waiting = false;
  Status read_status;
  auto enough_produced = [&] { return stop || produced >= std::min(count, consumed + batch); };
  auto enough_free = [&] { return stop || slots - (produced - consumed) >= batch; };
  auto produce = [&] {
    for (uint32_t k = 0; k < count; ++k) {
      {
        std::unique_lock lock(mutex);
        if (produced - consumed >= slots) {
          producer_waiting = true;
          changed.wait(lock, enough_free);
          producer_waiting = false;
        }
        if (stop) return;
      }
      // An exception may not leave the thread: no_throw turns it into a status.
      Status s = no_throw("copy_frames", [&] { return source.read_frame(k, ring[k % slots]); });
      std::lock_guard lock(mutex);
      if (!s.ok()) {
        read_status = std::move(s);
        stop = true;
      } else {
        ++produced;
      }
      if (consumer_waiting && enough_produced()) changed.notify_all();
      if (stop) return;
    }
  };
  std::optional<std::thread> producer;
  try {
    producer.emplace(produce);
  } catch (...) {
    return std::nullopt;  // no thread to be had: the caller copies in turn
  }
  Status write_status;
  for (uint32_t k = 0; k < count && write_status.ok(); ++k) {
    {
      std::unique_lock lock(mutex);
      if (produced <= k && !stop) {
        consumer_waiting = true;
        changed.wait(lock, enough_produced);
        consumer_waiting = false;
      }
      if (produced <= k) break;  // the reader failed
    }
    write_status = no_throw("copy_frames", [&] { return sink.write_frame(ring[k % slots]); });
    std::lock_guard lock(mutex);
    ++consumed;
    if (!write_status.ok()) stop = true;
    if (producer_waiting && enough_free()) changed.notify_all();
  }
  {
    // The producer may wait for room that a failed write will not make.
    std::lock_guard lock(mutex);
    stop = stop || consumed < count;
  }
  changed.notify_all();
  producer->join();
  if (!read_status.ok()) return read_status;
  if (!write_status.ok()) return write_status;
  return sink.finish();
}
#endif

}  // namespace

Status copy_frames(FrameSource& source, FrameSink& sink) {
  return no_throw("copy_frames", [&]() -> Status {
    if (std::optional<Status> s = copy_blocks(source, sink)) return *std::move(s);
#if !defined(__EMSCRIPTEN__)
    if (std::optional<Status> s = copy_through_ring(source, sink)) return *std::move(s);
#endif
    std::vector<float> frame(source.info().floats_per_frame());
    for (uint32_t k = 0; k < source.info().frame_count; ++k) {
      MESHSEQ_RETURN_IF_ERROR(source.read_frame(k, frame));
      MESHSEQ_RETURN_IF_ERROR(sink.write_frame(frame));
    }
    return sink.finish();
  });
}

}  // namespace meshseq
