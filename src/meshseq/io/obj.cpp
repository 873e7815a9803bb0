// OBJ parsing and writing, the single-file OBJ reader and writer, and the
// --mesh connectivity of point caches.
#include "meshseq/io/obj.h"

#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstring>
#include <iterator>

#include "meshseq/core/file.h"
#include "meshseq/io/io_internal.h"
#include "meshseq/version.h"

namespace meshseq::io {

namespace {

inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
inline const char* skip_blank(const char* p, const char* end) {
  while (p < end && is_blank(*p)) ++p;
  return p;
}
inline const char* token_end(const char* p, const char* end) {
  while (p < end && !is_blank(*p)) ++p;
  return p;
}
// A token for a message, cut to a readable length.
std::string_view token_text(const char* p, const char* end) {
  const char* e = token_end(p, end);
  return std::string_view(p, static_cast<size_t>(std::min<ptrdiff_t>(e - p, 40)));
}

class ObjParser {
 public:
  ObjParser(std::string_view name, ObjMesh* mesh) : name_(name), mesh_(mesh) {}

  Status parse(std::string_view text) {
    const char* p = text.data();
    const char* const end = p + text.size();
    if (text.starts_with("\xEF\xBB\xBF")) p += 3;  // a UTF-8 byte order mark
    while (p < end) {
      ++line_;
      const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(end - p)));
      if (!eol) eol = end;
      const char* q = skip_blank(p, eol);
      if (q < eol && (q + 1 == eol || is_blank(q[1]))) {
        if (*q == 'v') {
          MESHSEQ_RETURN_IF_ERROR(parse_vertex(q + 1, eol));
        } else if (*q == 'f') {
          MESHSEQ_RETURN_IF_ERROR(parse_face(q + 1, eol));
        }
      }
      // Everything else (vt, vn, g, usemtl, comments, blank lines) is skipped.
      p = eol == end ? end : eol + 1;
    }
    return finish();
  }

 private:
  Status parse_vertex(const char* p, const char* eol) {
    float xyz[3];
    for (int c = 0; c < 3; ++c) {
      p = skip_blank(p, eol);
      if (p == eol || *p == '#') {
        return Corrupt("{}: line {}: 'v' needs 3 coordinates, found {}", name_, line_, c);
      }
      const char* start = p;
      if (*p == '+') ++p;
      auto [ptr, ec] = std::from_chars(p, eol, xyz[c], std::chars_format::general);
      if (ec == std::errc::result_out_of_range) {
        // from_chars refuses values that leave float32's range; underflow to
        // zero or a subnormal is a valid coordinate, overflow is not.
        double d = 0.0;
        auto [ptr2, ec2] = std::from_chars(p, eol, d, std::chars_format::general);
        if (ec2 != std::errc() || std::fabs(d) > static_cast<double>(FLT_MAX)) {
          return Corrupt("{}: line {}: coordinate '{}' is outside the float32 range", name_, line_,
                         token_text(start, eol));
        }
        xyz[c] = static_cast<float>(d);
        ptr = ptr2;
      } else if (ec != std::errc()) {
        return Corrupt("{}: line {}: bad coordinate '{}'", name_, line_, token_text(start, eol));
      }
      if (ptr < eol && !is_blank(*ptr) && *ptr != '#') {
        return Corrupt("{}: line {}: bad coordinate '{}'", name_, line_, token_text(start, eol));
      }
      p = ptr;
    }
    // A fourth value (w) or vertex colours may follow: ignored.
    mesh_->positions.insert(mesh_->positions.end(), xyz, xyz + 3);
    return {};
  }

  Status parse_face(const char* p, const char* eol) {
    corners_.clear();
    const uint64_t have = mesh_->positions.size() / 3;
    for (;;) {
      p = skip_blank(p, eol);
      if (p == eol || *p == '#') break;
      const char* end = token_end(p, eol);
      const char* s = *p == '+' ? p + 1 : p;
      int64_t index = 0;
      auto [ptr, ec] = std::from_chars(s, end, index);
      // "a", "a/b", "a//c", "a/b/c": only the position index matters.
      if (ec != std::errc() || (ptr < end && *ptr != '/')) {
        return Corrupt("{}: line {}: bad vertex index '{}'", name_, line_, token_text(p, eol));
      }
      uint64_t v = 0;
      if (index > 0) {
        v = static_cast<uint64_t>(index) - 1;
        if (v >= UINT32_MAX) {
          return LimitExceeded("{}: line {}: vertex index {} is beyond 2^32", name_, line_, index);
        }
        // Positive indices may point forward; checked against the final count.
        if (static_cast<uint64_t>(index) > max_index_) {
          max_index_ = static_cast<uint64_t>(index);
          max_index_line_ = line_;
        }
      } else if (index < 0) {
        const uint64_t back = uint64_t{0} - static_cast<uint64_t>(index);
        if (back > have) {
          return Corrupt("{}: line {}: relative index {} but only {} vertices precede it", name_, line_, index, have);
        }
        v = have - back;
      } else {
        return Corrupt("{}: line {}: vertex index 0 (OBJ indices start at 1)", name_, line_);
      }
      corners_.push_back(static_cast<uint32_t>(v));
      p = end;
    }
    if (corners_.size() < 3) {
      return Corrupt("{}: line {}: face with {} vertices (a face needs at least 3)", name_, line_, corners_.size());
    }
    for (size_t i = 1; i + 1 < corners_.size(); ++i) {
      mesh_->triangles.push_back({corners_[0], corners_[i], corners_[i + 1]});
    }
    if (corners_.size() > 3) ++mesh_->polygons_triangulated;
    return {};
  }

  Status finish() {
    const uint64_t count = mesh_->positions.size() / 3;
    if (count >= UINT32_MAX) {
      return LimitExceeded("{}: {} vertices, more than 2^32 - 1", name_, count);
    }
    if (max_index_ > count) {
      return Corrupt("{}: line {}: face references vertex {} but the file has {} vertices", name_, max_index_line_,
                     max_index_, count);
    }
    return {};
  }

  std::string_view name_;
  ObjMesh* mesh_;
  uint64_t line_ = 0;
  uint64_t max_index_ = 0;  // largest positive (1-based) index, and its line
  uint64_t max_index_line_ = 0;
  std::vector<uint32_t> corners_;
};

}  // namespace

Status parse_obj(std::string_view text, std::string_view name, ObjMesh* mesh) {
  mesh->positions.clear();
  mesh->triangles.clear();
  mesh->polygons_triangulated = 0;
  return no_throw(name, [&] { return ObjParser(name, mesh).parse(text); });
}

Status read_obj_file(const std::string& path, ObjMesh* mesh) {
  MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_file(path));
  std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  return parse_obj(text, path, mesh);
}

void append_obj_text(std::span<const float> xyz, const Connectivity& connectivity, std::string_view header,
                     std::string* out) {
  auto it = std::back_inserter(*out);
  if (!header.empty()) fmt::format_to(it, "# {}\n", header);
  // fmt prints a float as the shortest decimal that reads back as the same
  // float (Dragonbox): exact round trip with from_chars<float>.
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) {
    fmt::format_to(it, "v {} {} {}\n", xyz[i], xyz[i + 1], xyz[i + 2]);
  }
  for (const Triangle& t : connectivity.triangles) {
    fmt::format_to(it, "f {} {} {}\n", uint64_t{t[0]} + 1, uint64_t{t[1]} + 1, uint64_t{t[2]} + 1);
  }
}

namespace internal {

std::string polygons_note(const std::string& path, uint64_t polygons) {
  return fmt::format("{}: {} polygon{} of more than 3 vertices triangulated as fans", path, polygons,
                     polygons == 1 ? "" : "s");
}

namespace {

class ObjFileSource final : public FormatSource {
 public:
  ObjFileSource(std::string path, ObjMesh mesh, uint64_t bytes)
      : path_(std::move(path)), positions_(std::move(mesh.positions)), bytes_(bytes) {
    info_.frame_count = 1;
    info_.vertex_count = static_cast<uint32_t>(positions_.size() / 3);
    connectivity_.vertex_count = info_.vertex_count;
    connectivity_.triangles = std::move(mesh.triangles);
  }
  const SequenceInfo& info() const override { return info_; }
  const Connectivity* connectivity() const override { return &connectivity_; }
  Status read_frame(uint32_t, std::span<float> xyz) override {
    std::copy(positions_.begin(), positions_.end(), xyz.begin());
    return {};
  }
  std::string frame_location(uint32_t) const override { return path_; }
  uint64_t input_bytes() const override { return bytes_; }

 private:
  std::string path_;
  SequenceInfo info_;
  Connectivity connectivity_;
  std::vector<float> positions_;
  uint64_t bytes_;
};

class ObjFileSink final : public FrameSink {
 public:
  ObjFileSink(AtomicOutput out, const Connectivity& connectivity) : out_(std::move(out)), connectivity_(connectivity) {}

  Status write_frame(std::span<const float> xyz) override {
    if (written_ != 0) return InvalidArgument("{}: a .obj holds one frame", out_.path());
    if (xyz.size() != size_t{connectivity_.vertex_count} * 3) {
      return InvalidArgument("{}: frame of {} floats, need {}", out_.path(), xyz.size(),
                             size_t{connectivity_.vertex_count} * 3);
    }
    std::string text;
    append_obj_text(xyz, connectivity_,
                    fmt::format("meshseq {}: {} vertices, {} triangles", kVersionString, connectivity_.vertex_count,
                                connectivity_.triangles.size()),
                    &text);
    ++written_;
    return out_.write(text.data(), text.size());
  }
  Status finish() override {
    if (written_ != 1) return InvalidArgument("{}: no frame written", out_.path());
    return out_.commit();
  }

 private:
  AtomicOutput out_;
  Connectivity connectivity_;
  uint32_t written_ = 0;
};

}  // namespace

StatusOr<std::optional<Connectivity>> load_mesh_connectivity(const SourceOptions& options, uint32_t vertex_count,
                                                             const std::string& cache_path) {
  if (options.mesh_path.empty()) return std::optional<Connectivity>();
  ObjMesh mesh;
  MESHSEQ_RETURN_IF_ERROR(read_obj_file(options.mesh_path, &mesh));
  if (mesh.vertex_count() != vertex_count) {
    return InvalidArgument("{}: the mesh has {} vertices but {} has {} per frame", options.mesh_path,
                           mesh.vertex_count(), cache_path, vertex_count);
  }
  if (mesh.polygons_triangulated) {
    emit_note(options, polygons_note(options.mesh_path, mesh.polygons_triangulated));
  }
  Connectivity c;
  c.vertex_count = vertex_count;
  c.triangles = std::move(mesh.triangles);
  return std::optional<Connectivity>(std::move(c));
}

StatusOr<std::unique_ptr<FormatSource>> open_obj_source(const std::string& path, const SourceOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_file(path));
  ObjMesh mesh;
  MESHSEQ_RETURN_IF_ERROR(
      parse_obj(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path, &mesh));
  if (mesh.positions.empty()) return Corrupt("{}: no vertices ('v' lines): not an OBJ file?", path);
  if (mesh.polygons_triangulated) {
    emit_note(options, polygons_note(path, mesh.polygons_triangulated));
  }
  return std::unique_ptr<FormatSource>(std::make_unique<ObjFileSource>(path, std::move(mesh), bytes.size()));
}

StatusOr<std::unique_ptr<FrameSink>> open_obj_sink(const std::string& path, const SequenceInfo& info,
                                                   const Connectivity* connectivity, const SinkOptions& options) {
  if (!connectivity) {
    return InvalidArgument("{}: OBJ output needs faces: give the connectivity with --mesh", path);
  }
  if (info.frame_count != 1) {
    return InvalidArgument(
        "{}: a single .obj holds one frame but the sequence has {}: write a folder (out/) or a "
        "pattern (out/f_%04d.obj)",
        path, info.frame_count);
  }
  MESHSEQ_ASSIGN_OR_RETURN(AtomicOutput out, AtomicOutput::create(path, options.overwrite));
  return std::unique_ptr<FrameSink>(std::make_unique<ObjFileSink>(std::move(out), *connectivity));
}

}  // namespace internal

}  // namespace meshseq::io
