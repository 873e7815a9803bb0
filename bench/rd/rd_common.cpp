#include "rd_common.h"

#include <fmt/format.h>

#include <deque>
#include <nlohmann/json.hpp>

#include "meshseq/core/file.h"
#include "meshseq/io/formats.h"

namespace meshseq::rd {

StatusOr<Sequence> load_sequence(const std::string& path, const std::string& mesh) {
  io::SourceOptions options;
  options.mesh_path = mesh;
  MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<FrameSource> source, io::open_source(path, options));
  if (source->connectivity() == nullptr) {
    return InvalidArgument("{}: no faces (give the mesh of a point cache with --mesh)", path);
  }
  return read_all(*source);
}

Status write_sequence(const std::string& path, const Sequence& sequence) {
  io::SinkOptions options;
  options.overwrite = true;
  MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<FrameSink> sink,
                           io::open_sink(path, sequence.info, &sequence.connectivity, options));
  std::unique_ptr<FrameSource> source = make_memory_source(sequence);
  return copy_frames(*source, *sink);
}

StatusOr<connectivity::Method> parse_connectivity_method(const std::string& name) {
  if (name == "tg" || name == "auto") return connectivity::Method::kToumaGotsman;
  if (name == "index-delta") return connectivity::Method::kIndexDelta;
  return InvalidArgument("unknown connectivity method '{}' (tg, index-delta, auto)", name);
}

const char* connectivity_method_name(connectivity::Method m) {
  return m == connectivity::Method::kToumaGotsman ? "tg" : "index-delta";
}

StatusOr<connectivity::Encoded> encode_connectivity(const Connectivity& c, const std::string& method,
                                                    bool keep_vertex_order, connectivity::Method* used) {
  MESHSEQ_ASSIGN_OR_RETURN(connectivity::Method m, parse_connectivity_method(method));
  connectivity::EncodeOptions options;
  options.method = m;
  options.keep_vertex_order = keep_vertex_order;
  StatusOr<connectivity::Encoded> e = connectivity::encode(c, options);
  if (!e.ok() && method == "auto" && e.status().code() == StatusCode::kUnsupported) {
    options.method = m = connectivity::Method::kIndexDelta;
    e = connectivity::encode(c, options);
  }
  *used = m;
  return e;
}

std::vector<uint32_t> breadth_first_order(const Connectivity& c) {
  const uint32_t n = c.vertex_count;
  // Vertex -> neighbours, in face order (deterministic on both sides).
  std::vector<uint32_t> start(n + 1, 0);
  for (const Triangle& t : c.triangles) {
    for (uint32_t v : t) start[v + 1] += 2;
  }
  for (uint32_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> fill(start.begin(), start.end() - 1), adjacent(start[n]);
  for (const Triangle& t : c.triangles) {
    for (int i = 0; i < 3; ++i) {
      adjacent[fill[t[i]]++] = t[(i + 1) % 3];
      adjacent[fill[t[i]]++] = t[(i + 2) % 3];
    }
  }
  std::vector<uint32_t> order;
  order.reserve(n);
  std::vector<bool> seen(n, false);
  std::deque<uint32_t> queue;
  for (uint32_t seed = 0; seed < n; ++seed) {
    if (seen[seed]) continue;
    seen[seed] = true;
    queue.push_back(seed);
    while (!queue.empty()) {
      const uint32_t v = queue.front();
      queue.pop_front();
      order.push_back(v);
      for (uint32_t k = start[v]; k < start[v + 1]; ++k) {
        if (!seen[adjacent[k]]) {
          seen[adjacent[k]] = true;
          queue.push_back(adjacent[k]);
        }
      }
    }
  }
  return order;
}

std::vector<uint32_t> coding_order(const connectivity::Decoded& decoded) {
  if (decoded.traversal_order.size() == decoded.connectivity.vertex_count) {
    return decoded.traversal_order;
  }
  return breadth_first_order(decoded.connectivity);
}

void write_magic(ByteWriter& w, std::string_view magic) {
  w.write_string(magic);
  w.write_le<uint8_t>(1);
}

Status read_magic(ByteReader& r, std::string_view magic, const std::string& name) {
  std::string got(magic.size(), '\0');
  uint8_t version = 0;
  if (!r.read_bytes(got.data(), got.size()) || !r.read_le(&version)) {
    return Truncated("{}: truncated header", name);
  }
  if (got != magic) return Corrupt("{}: not a {} file", name, magic);
  if (version != 1) return Unsupported("{}: version {}", name, version);
  return Status();
}

void write_block(ByteWriter& w, std::span<const uint8_t> bytes) {
  w.write_varint(bytes.size());
  w.write_bytes(bytes);
}

Status read_block(ByteReader& r, std::span<const uint8_t>* out, const std::string& what) {
  uint64_t n = 0;
  if (!r.read_varint(&n) || !r.read_span(n, out)) {
    return Truncated("{}: truncated at byte {}", what, r.position());
  }
  return Status();
}

Status write_correspondence(const std::string& path, const Correspondence& c) {
  ByteWriter w;
  write_magic(w, "RDID");
  w.write_varint(c.frames.size());
  for (const auto& ids : c.frames) {
    w.write_varint(ids.size());
    for (uint32_t id : ids) w.write_le<uint32_t>(id);
  }
  return write_file_atomic(path, w.bytes(), true);
}

StatusOr<Correspondence> read_correspondence(const std::string& path) {
  MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_file(path));
  ByteReader r(bytes);
  MESHSEQ_RETURN_IF_ERROR(read_magic(r, "RDID", path));
  uint64_t frames = 0;
  if (!r.read_varint(&frames) || frames > r.remaining()) return Corrupt("{}: bad frame count", path);
  Correspondence c;
  c.frames.resize(frames);
  for (auto& ids : c.frames) {
    uint64_t n = 0;
    if (!r.read_varint(&n) || n > r.remaining() / 4) return Truncated("{}: truncated", path);
    ids.resize(n);
    for (uint32_t& id : ids) (void)r.read_le(&id);
  }
  return c;
}

Status write_report(const std::string& path, const EncodeReport& r) {
  nlohmann::json j;
  j["coder"] = r.coder;
  j["params"] = r.params;
  j["bytes"] = r.bytes;
  j["connectivity_bytes"] = r.connectivity_bytes;
  j["connectivity_method"] = r.connectivity_method;
  j["encode_seconds"] = r.seconds;
  const std::string text = j.dump(2) + "\n";
  return write_file_atomic(path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()),
                           true);
}

}  // namespace meshseq::rd
