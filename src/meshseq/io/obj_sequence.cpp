// OBJ sequences: one OBJ file per frame, named by a folder (its *.obj files in
// natural order of the numbers in their names) or by a printf pattern
// ("frames/f_%04d.obj", counted upward from the start number until a file is
// missing). read_frame(k) reads and parses file k alone; every frame must
// have the vertex count and the faces of the first.
//
// The writer puts every frame in a staging folder next to the output and
// moves them into place in finish(), so a failed run leaves the old output as
// it was (see docs/FORMATS.md for what -y replaces).
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <set>

#include "meshseq/core/file.h"
#include "meshseq/io/io_internal.h"
#include "meshseq/io/obj.h"
#include "meshseq/version.h"

namespace meshseq::io::internal {

namespace fs = std::filesystem;

namespace {

// A printf pattern with one integer conversion: prefix %[0][width]d suffix.
struct FramePattern {
  std::string prefix, suffix;
  int width = 0;
  bool zero_pad = false;

  std::string name(uint64_t n) const {
    return zero_pad ? fmt::format("{}{:0{}d}{}", prefix, n, width, suffix)
                    : fmt::format("{}{:{}d}{}", prefix, n, width, suffix);
  }
};

std::optional<FramePattern> parse_frame_pattern(std::string_view path) {
  FramePattern p;
  bool found = false;
  std::string* part = &p.prefix;
  for (size_t i = 0; i < path.size(); ++i) {
    if (path[i] != '%') {
      part->push_back(path[i]);
      continue;
    }
    if (i + 1 < path.size() && path[i + 1] == '%') {  // "%%" is a literal '%'
      part->push_back('%');
      ++i;
      continue;
    }
    size_t j = i + 1;
    bool zero = j < path.size() && path[j] == '0';
    if (zero) ++j;
    int width = 0;
    while (j < path.size() && std::isdigit(static_cast<unsigned char>(path[j])) && width < 100) {
      width = width * 10 + (path[j] - '0');
      ++j;
    }
    if (j >= path.size() || path[j] != 'd' || found || width > 32) return std::nullopt;
    found = true;
    p.zero_pad = zero;
    p.width = width;
    part = &p.suffix;
    i = j;
  }
  if (!found) return std::nullopt;
  return p;
}

// Natural order: runs of digits compare as numbers ("f_2" < "f_10"), the
// rest byte by byte; equal names up to leading zeros fall back to bytes.
bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  auto digit = [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; };
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      size_t ie = i, je = j;
      while (ie < a.size() && digit(a[ie])) ++ie;
      while (je < b.size() && digit(b[je])) ++je;
      size_t is = i, js = j;  // skip leading zeros
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      const size_t la = ie - is, lb = je - js;
      if (la != lb) return la < lb;
      const int c = a.compare(is, la, b, js, lb);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return (a.size() - i) < (b.size() - j);
  return a < b;
}

bool has_obj_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".obj";
}

bool is_file(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

// The .obj files of a folder, in natural order of their names.
Status list_folder(const std::string& dir, std::vector<std::string>* files) {
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) return IoError("{}: cannot list the folder: {}", dir, ec.message());
  std::vector<std::string> names;
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    std::error_code ec2;
    if (has_obj_extension(it->path()) && it->is_regular_file(ec2)) {
      names.push_back(it->path().filename().string());
    }
  }
  if (ec) return IoError("{}: cannot list the folder: {}", dir, ec.message());
  if (names.empty()) return Corrupt("{}: the folder holds no .obj files", dir);
  std::sort(names.begin(), names.end(), natural_less);
  for (const std::string& n : names) files->push_back((fs::path(dir) / n).string());
  return {};
}

Status list_pattern(const std::string& path, const FramePattern& pattern, std::optional<uint32_t> start_number,
                    std::vector<std::string>* files) {
  uint64_t start = 0;
  if (start_number) {
    start = *start_number;
    if (!is_file(pattern.name(start))) {
      return IoError("{}: the first frame {} does not exist (start number {})", path, pattern.name(start), start);
    }
  } else if (is_file(pattern.name(0))) {
    start = 0;
  } else if (is_file(pattern.name(1))) {
    start = 1;
  } else {
    return IoError("{}: no frame files: neither {} nor {} exists", path, pattern.name(0), pattern.name(1));
  }
  for (uint64_t n = start; n <= UINT32_MAX; ++n) {
    std::string name = pattern.name(n);
    if (!is_file(name)) {
      // A missing frame followed by more frames is a gap, not the end.
      if (is_file(pattern.name(n + 1))) {
        return IoError("{}: frame file {} is missing but {} exists", path, name, pattern.name(n + 1));
      }
      break;
    }
    files->push_back(std::move(name));
  }
  return {};
}

class ObjSequenceSource final : public FormatSource {
 public:
  ObjSequenceSource(std::vector<std::string> files, uint64_t bytes, ObjMesh first)
      : files_(std::move(files)), bytes_(bytes), first_positions_(std::move(first.positions)) {
    info_.frame_count = static_cast<uint32_t>(files_.size());
    info_.vertex_count = static_cast<uint32_t>(first_positions_.size() / 3);
    connectivity_.vertex_count = info_.vertex_count;
    connectivity_.triangles = std::move(first.triangles);
  }

  const SequenceInfo& info() const override { return info_; }
  const Connectivity* connectivity() const override { return &connectivity_; }
  std::string frame_location(uint32_t index) const override {
    return fmt::format("{} (frame {})", files_[index], index);
  }
  uint64_t input_bytes() const override { return bytes_; }

  Status read_frame(uint32_t index, std::span<float> xyz) override {
    if (index == 0) {
      std::copy(first_positions_.begin(), first_positions_.end(), xyz.begin());
      return {};
    }
    const std::string& file = files_[index];
    MESHSEQ_RETURN_IF_ERROR(read_obj_file(file, &scratch_));
    if (scratch_.vertex_count() != info_.vertex_count) {
      return Corrupt("{} (frame {}): {} vertices, but the first frame {} has {}", file, index, scratch_.vertex_count(),
                     files_[0], info_.vertex_count);
    }
    const auto& mine = scratch_.triangles;
    const auto& first = connectivity_.triangles;
    if (mine.size() != first.size()) {
      return Corrupt("{} (frame {}): {} triangles, but the first frame {} has {}", file, index, mine.size(), files_[0],
                     first.size());
    }
    auto diff = std::mismatch(mine.begin(), mine.end(), first.begin());
    if (diff.first != mine.end()) {
      const Triangle& a = *diff.first;
      const Triangle& b = *diff.second;
      return Corrupt(
          "{} (frame {}): faces differ from the first frame {}: triangle {} is {} {} {} there, "
          "{} {} {} here",
          file, index, files_[0], diff.first - mine.begin() + 1, uint64_t{b[0]} + 1, uint64_t{b[1]} + 1,
          uint64_t{b[2]} + 1, uint64_t{a[0]} + 1, uint64_t{a[1]} + 1, uint64_t{a[2]} + 1);
    }
    std::copy(scratch_.positions.begin(), scratch_.positions.end(), xyz.begin());
    return {};
  }

 private:
  std::vector<std::string> files_;
  uint64_t bytes_;
  SequenceInfo info_;
  Connectivity connectivity_;
  std::vector<float> first_positions_;
  ObjMesh scratch_;  // reused from frame to frame
};

// ---------------------------------------------------------------------------
// Writer.

std::string strip_trailing_slashes(std::string s) {
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

std::string parent_of(const std::string& path) {
  fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

// Creates the missing folders of `dir`, recording them (outermost first) so
// that a failed run can remove them again.
Status create_folders(const std::string& dir, std::vector<std::string>* created) {
  std::vector<std::string> missing;
  std::error_code ec;
  for (fs::path p = dir; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p.string());
    if (p == p.parent_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (!fs::create_directory(*it, ec) && ec) {
      return IoError("{}: cannot create the folder: {}", *it, ec.message());
    }
    created->push_back(*it);
  }
  return {};
}

StatusOr<std::string> make_staging_dir(const std::string& parent, const std::string& tag) {
  std::string tmpl = (fs::path(parent) / ("." + tag + ".meshseq-tmp-XXXXXX")).string();
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  if (!::mkdtemp(buf.data())) {
    return IoError("{}: cannot create a temporary folder: {}", parent, std::strerror(errno));
  }
  return std::string(buf.data());
}

class ObjSequenceSink final : public FrameSink {
 public:
  enum class Kind { kPattern, kNewFolder, kExistingFolder };

  struct Plan {
    Kind kind = Kind::kPattern;
    std::string target;  // the pattern or the folder
    std::optional<FramePattern> pattern;
    std::vector<std::string> final_paths;  // frame k goes to final_paths[k]
    std::string staging;                   // folder holding the frames until finish()
    std::vector<std::string> created;      // folders made by the sink
    uint32_t start_number = 1;
    bool overwrite = false;
  };

  ObjSequenceSink(Plan plan, const SequenceInfo& info, const Connectivity& connectivity)
      : plan_(std::move(plan)), info_(info), connectivity_(connectivity) {}

  ~ObjSequenceSink() override {
    if (finished_) return;
    std::error_code ec;
    fs::remove_all(plan_.staging, ec);
    for (auto it = plan_.created.rbegin(); it != plan_.created.rend(); ++it) {
      fs::remove(*it, ec);  // only removes a folder left empty
    }
  }

  Status write_frame(std::span<const float> xyz) override {
    if (written_ >= info_.frame_count) {
      return InvalidArgument("{}: more than the {} frames announced", plan_.target, info_.frame_count);
    }
    if (xyz.size() != info_.floats_per_frame()) {
      return InvalidArgument("{}: frame of {} floats, need {}", plan_.target, xyz.size(), info_.floats_per_frame());
    }
    const std::string& final_path = plan_.final_paths[written_];
    text_.clear();
    append_obj_text(xyz, connectivity_,
                    fmt::format("meshseq {}: frame {} of {}, {} vertices, {} triangles", kVersionString, written_,
                                info_.frame_count, info_.vertex_count, connectivity_.triangles.size()),
                    &text_);
    MESHSEQ_ASSIGN_OR_RETURN(AtomicOutput out, AtomicOutput::create(staged(final_path), false));
    MESHSEQ_RETURN_IF_ERROR(out.write(text_.data(), text_.size()));
    MESHSEQ_RETURN_IF_ERROR(out.commit());
    ++written_;
    return {};
  }

  Status finish() override {
    if (written_ != info_.frame_count) {
      return InvalidArgument("{}: {} frames written, {} announced", plan_.target, written_, info_.frame_count);
    }
    if (plan_.kind == Kind::kNewFolder) {
      if (std::rename(plan_.staging.c_str(), plan_.target.c_str()) != 0) {
        return IoError("{}: cannot move the frames into place: {}", plan_.target, std::strerror(errno));
      }
      finished_ = true;
      return {};
    }
    if (!plan_.overwrite) {
      for (const std::string& p : plan_.final_paths) {
        if (path_exists(p)) return InvalidArgument("{}: output exists (use -y to overwrite)", p);
      }
    }
    for (const std::string& p : plan_.final_paths) {
      if (std::rename(staged(p).c_str(), p.c_str()) != 0) {
        return IoError("{}: cannot move the frame into place: {}", p, std::strerror(errno));
      }
    }
    finished_ = true;
    std::error_code ec;
    fs::remove(plan_.staging, ec);
    if (plan_.overwrite) return remove_stale_frames();
    return {};
  }

 private:
  std::string staged(const std::string& final_path) const {
    return (fs::path(plan_.staging) / fs::path(final_path).filename()).string();
  }

  // With -y the new sequence replaces the old one: old frame files that the
  // new frames did not overwrite would otherwise be read back as part of it.
  Status remove_stale_frames() {
    std::error_code ec;
    if (plan_.kind == Kind::kExistingFolder) {
      std::set<std::string> mine(plan_.final_paths.begin(), plan_.final_paths.end());
      std::vector<fs::path> stale;
      // increment(ec), not ++: a folder that changes under us must not throw.
      for (fs::directory_iterator it(plan_.target, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
        if (has_obj_extension(it->path()) && !mine.count(it->path().string())) {
          stale.push_back(it->path());
        }
      }
      for (const auto& p : stale) fs::remove(p, ec);
      return {};
    }
    const FramePattern& pattern = *plan_.pattern;
    for (uint64_t n = 0; n < plan_.start_number; ++n) fs::remove(pattern.name(n), ec);
    for (uint64_t n = uint64_t{plan_.start_number} + info_.frame_count; fs::remove(pattern.name(n), ec); ++n) {
    }
    return {};
  }

  Plan plan_;
  SequenceInfo info_;
  Connectivity connectivity_;
  uint32_t written_ = 0;
  bool finished_ = false;
  std::string text_;
};

// The names a pattern output of `frames` frames would touch: its frames and
// any frames of an older sequence before or after them.
Status refuse_existing_pattern(const std::string& path, const FramePattern& pattern, uint64_t start, uint64_t frames) {
  for (uint64_t n = 0; n <= start + frames; ++n) {
    if (path_exists(pattern.name(n))) {
      return InvalidArgument("{}: output exists: {} (use -y to overwrite)", path, pattern.name(n));
    }
  }
  return {};
}

Status refuse_existing_folder(const std::string& dir, bool overwrite) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return {};
  if (!fs::is_directory(dir, ec)) {
    return InvalidArgument("{}: exists and is not a folder", dir);
  }
  if (overwrite) return {};
  for (fs::directory_iterator it(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
    if (has_obj_extension(it->path())) {
      return InvalidArgument("{}: output exists: the folder holds {} (use -y to overwrite)", dir,
                             it->path().filename().string());
    }
  }
  return {};
}

}  // namespace

bool is_frame_pattern(std::string_view path) { return parse_frame_pattern(path).has_value(); }

StatusOr<std::unique_ptr<FormatSource>> open_obj_sequence_source(const std::string& path,
                                                                 const SourceOptions& options) {
  std::vector<std::string> files;
  if (std::optional<FramePattern> pattern = parse_frame_pattern(path)) {
    MESHSEQ_RETURN_IF_ERROR(list_pattern(path, *pattern, options.start_number, &files));
  } else {
    MESHSEQ_RETURN_IF_ERROR(list_folder(path, &files));
  }
  if (files.size() > UINT32_MAX) return LimitExceeded("{}: more than 2^32 frames", path);
  uint64_t bytes = 0;
  for (const std::string& f : files) {
    std::error_code ec;
    const uintmax_t size = fs::file_size(f, ec);
    if (!ec) bytes += size;
  }
  ObjMesh first;
  MESHSEQ_RETURN_IF_ERROR(read_obj_file(files[0], &first));
  if (first.positions.empty()) {
    return Corrupt("{}: no vertices ('v' lines): not an OBJ file?", files[0]);
  }
  if (first.polygons_triangulated) {
    emit_note(options, polygons_note(files[0], first.polygons_triangulated) + " (the same in every frame)");
  }
  return std::unique_ptr<FormatSource>(std::make_unique<ObjSequenceSource>(std::move(files), bytes, std::move(first)));
}

Status check_obj_sequence_sink_path(const std::string& path, const SinkOptions& options) {
  if (std::optional<FramePattern> pattern = parse_frame_pattern(path)) {
    if (options.overwrite) return {};
    for (uint64_t n : {uint64_t{0}, uint64_t{1}, uint64_t{options.start_number}}) {
      if (path_exists(pattern->name(n))) {
        return InvalidArgument("{}: output exists: {} (use -y to overwrite)", path, pattern->name(n));
      }
    }
    return {};
  }
  return refuse_existing_folder(strip_trailing_slashes(path), options.overwrite);
}

StatusOr<std::unique_ptr<FrameSink>> open_obj_sequence_sink(const std::string& path, const SequenceInfo& info,
                                                            const Connectivity* connectivity,
                                                            const SinkOptions& options) {
  if (!connectivity) {
    return InvalidArgument("{}: OBJ output needs faces: give the connectivity with --mesh", path);
  }
  ObjSequenceSink::Plan plan;
  plan.overwrite = options.overwrite;
  plan.start_number = options.start_number;
  const uint64_t start = options.start_number;
  if (start + info.frame_count > UINT32_MAX) {
    return InvalidArgument("{}: frame numbers beyond 2^32", path);
  }
  std::string parent;
  if ((plan.pattern = parse_frame_pattern(path))) {
    plan.kind = ObjSequenceSink::Kind::kPattern;
    plan.target = path;
    if (!options.overwrite) {
      MESHSEQ_RETURN_IF_ERROR(refuse_existing_pattern(path, *plan.pattern, start, info.frame_count));
    }
    const std::string first = plan.pattern->name(start);
    parent = parent_of(first);
    for (uint64_t k = 0; k < info.frame_count; ++k) {
      std::string name = plan.pattern->name(start + k);
      if (parent_of(name) != parent) {
        return InvalidArgument("{}: the pattern must vary the file name only", path);
      }
      plan.final_paths.push_back(std::move(name));
    }
    MESHSEQ_RETURN_IF_ERROR(create_folders(parent, &plan.created));
    MESHSEQ_ASSIGN_OR_RETURN(plan.staging, make_staging_dir(parent, fs::path(first).filename().string()));
  } else {
    plan.target = strip_trailing_slashes(path);
    MESHSEQ_RETURN_IF_ERROR(refuse_existing_folder(plan.target, options.overwrite));
    for (uint64_t k = 0; k < info.frame_count; ++k) {
      plan.final_paths.push_back((fs::path(plan.target) / fmt::format("frame_{:04d}.obj", start + k)).string());
    }
    std::error_code ec;
    if (fs::is_directory(plan.target, ec)) {
      plan.kind = ObjSequenceSink::Kind::kExistingFolder;
      MESHSEQ_ASSIGN_OR_RETURN(plan.staging, make_staging_dir(plan.target, "frames"));
    } else {
      plan.kind = ObjSequenceSink::Kind::kNewFolder;
      parent = parent_of(plan.target);
      MESHSEQ_RETURN_IF_ERROR(create_folders(parent, &plan.created));
      MESHSEQ_ASSIGN_OR_RETURN(plan.staging, make_staging_dir(parent, fs::path(plan.target).filename().string()));
      // The staging folder becomes the output folder: mkdtemp made it 0700,
      // give it the usual permissions (0777 & ~umask).
      const mode_t mask = ::umask(0);
      ::umask(mask);
      ::chmod(plan.staging.c_str(), 0777 & ~mask);
    }
  }
  return std::unique_ptr<FrameSink>(std::make_unique<ObjSequenceSink>(std::move(plan), info, *connectivity));
}

}  // namespace meshseq::io::internal
