// Loading a glTF document (gltf_internal.h): the GLB container checked, a
// JSON pre-pass for what tinygltf cannot load (EXT_meshopt_compression's
// fallback buffers, which hold no data), tinygltf for the model, the
// compressed views decoded, accessors checked; and the animation arithmetic.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "meshseq/core/byte_io.h"
#include "meshseq/core/file.h"
#include "meshseq/io/gltf_internal.h"
#include "meshseq/io/gltf_meshopt.h"
#include "meshseq/io/io_internal.h"

namespace meshseq::io::internal {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// tinygltf takes lengths as unsigned int, and GLB stores a uint32 length.
constexpr uint64_t kMaxFileBytes = 0xFFFFFFFFull;
// Decoded EXT_meshopt_compression views, in total: the codec compresses
// constant bytes up to about 500:1, so a bound on the ratio to the file (and
// 4 GiB) keeps a small file from claiming huge buffers.
constexpr uint64_t kMaxDecodedRatio = 1024;
constexpr uint64_t kDecodedAllowance = uint64_t{16} << 20;
// What the pre-pass gives a fallback buffer so that tinygltf loads it (one
// byte; its declared length is kept aside).
constexpr const char* kPlaceholderUri = "data:application/octet-stream;base64,AA==";

uint32_t read_uint(const uint8_t* p, int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return p[0];
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

// A component as float: normalized integers by the core spec's formulas
// (max(q / 127, -1), q / 255, ...), others as their value.
float read_float(const uint8_t* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? p[0] / 255.0f : static_cast<float>(p[0]);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      const auto q = static_cast<float>(read_uint(p, type));
      return normalized ? q / 65535.0f : q;
    }
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::fmax(v / 127.0f, -1.0f) : static_cast<float>(v);
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::fmax(v / 32767.0f, -1.0f) : static_cast<float>(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      const auto q = static_cast<float>(read_uint(p, type));
      return normalized ? static_cast<float>(q / 4294967295.0) : q;
    }
    default:
      return 0.0f;
  }
}

// tinygltf set-up: our own file access (no shell expansion, size limit, byte
// count) and no image decoding.
struct FileAccess {
  uint64_t bytes = 0;
};

bool fs_exists(const std::string& path, void*) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}
std::string fs_expand(const std::string& path, void*) { return path; }
bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  StatusOr<std::vector<uint8_t>> bytes = read_file(path, kMaxFileBytes);
  if (!bytes.ok()) {
    if (err) *err = bytes.status().message();
    return false;
  }
  *out = std::move(bytes).value();
  static_cast<FileAccess*>(user)->bytes += out->size();
  return true;
}
bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "meshseq does not write through tinygltf's file callbacks";
  return false;
}
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}

std::string one_line(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// The GLB container, checked before tinygltf sees it so that errors name
// byte offsets. Sets the JSON chunk's length.
Status check_glb(const std::string& path, std::span<const uint8_t> bytes, uint32_t* json_length) {
  ByteReader r(bytes);
  uint32_t magic = 0, version = 0, length = 0, json_type = 0;
  if (!(r.read_le(&magic) && r.read_le(&version) && r.read_le(&length))) {
    return Truncated("{}: truncated: a GLB header needs 12 bytes, the file has {}", path, bytes.size());
  }
  if (magic != 0x46546C67) return Corrupt("{}: not a GLB file (no \"glTF\" magic at offset 0)", path);
  if (version != 2) return Unsupported("{}: GLB version {} at offset 4 (only 2 is read)", path, version);
  if (length > bytes.size()) {
    return Truncated("{}: truncated: the GLB header (offset 8) says {} bytes, the file has {}", path, length,
                     bytes.size());
  }
  if (length < bytes.size()) {
    return Corrupt("{}: {} bytes after the end of the GLB data (offset {})", path, bytes.size() - length, length);
  }
  if (!(r.read_le(json_length) && r.read_le(&json_type))) {
    return Truncated("{}: truncated: no JSON chunk header at offset 12", path);
  }
  if (json_type != 0x4E4F534A) return Corrupt("{}: the chunk at offset 12 is not JSON", path);
  if (*json_length > r.remaining()) {
    return Truncated("{}: truncated: the JSON chunk at offset 20 needs {} bytes, {} remain", path, *json_length,
                     r.remaining());
  }
  (void)r.skip(*json_length);
  if (r.at_end()) return {};
  const size_t bin_at = r.position();
  uint32_t bin_length = 0, bin_type = 0;
  if (!(r.read_le(&bin_length) && r.read_le(&bin_type))) {
    return Truncated("{}: truncated: incomplete chunk header at offset {}", path, bin_at);
  }
  if (bin_type != 0x004E4942) return Corrupt("{}: the chunk at offset {} is not BIN", path, bin_at);
  if (bin_length > r.remaining()) {
    return Truncated("{}: truncated: the BIN chunk at offset {} needs {} bytes, {} remain", path, bin_at + 8,
                     bin_length, r.remaining());
  }
  return {};
}

// What the pre-pass learns from the JSON (with 64-bit integers, which
// tinygltf's extension values would truncate to int).
struct MeshoptView {
  uint64_t buffer = 0, byte_offset = 0, byte_length = 0, byte_stride = 0, count = 0;
  MeshoptMode mode = MeshoptMode::kAttributes;
  MeshoptFilter filter = MeshoptFilter::kNone;
};
struct PrePass {
  std::map<size_t, uint64_t> fallback_lengths;  // buffer index -> declared byteLength
  std::map<size_t, MeshoptView> meshopt_views;
  bool patched = false;
};

StatusOr<uint64_t> json_uint(const json& o, const char* key, const std::string& what, bool required,
                             uint64_t fallback = 0) {
  auto it = o.find(key);
  if (it == o.end()) {
    if (required) return Corrupt("{}: no \"{}\"", what, key);
    return fallback;
  }
  if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<int64_t>() >= 0)) {
    return Corrupt("{}: \"{}\" is not a non-negative integer", what, key);
  }
  return it->get<uint64_t>();
}

// Reads what the pre-pass needs and gives every fallback buffer without a
// URI the placeholder.
Status pre_pass(const std::string& path, bool binary, json* root, PrePass* out) {
  if (!root->is_object()) return Corrupt("{}: invalid glTF: the JSON is not an object", path);
  auto buffers = root->find("buffers");
  if (buffers != root->end() && buffers->is_array()) {
    for (size_t i = 0; i < buffers->size(); ++i) {
      json& b = (*buffers)[i];
      if (!b.is_object() || b.contains("uri") || (binary && i == 0)) continue;
      const json* ext = nullptr;
      if (auto e = b.find("extensions"); e != b.end() && e->is_object()) {
        if (auto m = e->find("EXT_meshopt_compression"); m != e->end()) ext = &*m;
      }
      const std::string what = fmt::format("{}: buffer {}", path, i);
      if (!ext) {
        return Corrupt("{} has no uri{}", what, binary ? " (only buffer 0 can be the GLB's BIN chunk)" : "");
      }
      MESHSEQ_ASSIGN_OR_RETURN(out->fallback_lengths[i], json_uint(b, "byteLength", what, true));
      b["uri"] = kPlaceholderUri;
      b["byteLength"] = 1;
      out->patched = true;
    }
  }
  auto views = root->find("bufferViews");
  if (views == root->end() || !views->is_array()) return {};
  for (size_t i = 0; i < views->size(); ++i) {
    const json& v = (*views)[i];
    if (!v.is_object()) continue;
    auto e = v.find("extensions");
    if (e == v.end() || !e->is_object()) continue;
    auto m = e->find("EXT_meshopt_compression");
    if (m == e->end()) continue;
    const std::string what = fmt::format("{}: buffer view {}: EXT_meshopt_compression", path, i);
    if (!m->is_object()) return Corrupt("{} is not an object", what);
    MeshoptView mv;
    MESHSEQ_ASSIGN_OR_RETURN(mv.buffer, json_uint(*m, "buffer", what, true));
    MESHSEQ_ASSIGN_OR_RETURN(mv.byte_offset, json_uint(*m, "byteOffset", what, false));
    MESHSEQ_ASSIGN_OR_RETURN(mv.byte_length, json_uint(*m, "byteLength", what, true));
    MESHSEQ_ASSIGN_OR_RETURN(mv.byte_stride, json_uint(*m, "byteStride", what, true));
    MESHSEQ_ASSIGN_OR_RETURN(mv.count, json_uint(*m, "count", what, true));
    auto mode = m->find("mode");
    if (mode == m->end() || !mode->is_string() || !meshopt_mode_from_name(mode->get<std::string>(), &mv.mode)) {
      return Corrupt("{}: no valid \"mode\"", what);
    }
    auto filter = m->find("filter");
    if (filter != m->end() &&
        (!filter->is_string() || !meshopt_filter_from_name(filter->get<std::string>(), &mv.filter))) {
      return Corrupt("{}: invalid \"filter\"", what);
    }
    out->meshopt_views[i] = mv;
  }
  return {};
}

// The patched file: the JSON replaced (and for a GLB its BIN chunk kept).
std::vector<uint8_t> rebuild(const json& root, bool binary, std::span<const uint8_t> bytes, uint32_t json_length) {
  std::string text = root.dump();
  std::vector<uint8_t> out;
  if (!binary) {
    out.assign(text.begin(), text.end());
    return out;
  }
  while (text.size() % 4) text += ' ';
  const std::span<const uint8_t> rest = bytes.subspan(20 + size_t{json_length});
  const uint64_t total = 20 + text.size() + rest.size();
  auto put32 = [&](uint64_t x) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(x >> (8 * i)));
  };
  out.reserve(total);
  put32(0x46546C67);
  put32(2);
  put32(total);
  put32(text.size());
  put32(0x4E4F534A);
  out.insert(out.end(), text.begin(), text.end());
  out.insert(out.end(), rest.begin(), rest.end());
  return out;
}

// Decodes every EXT_meshopt_compression view into doc->decoded_views.
Status decode_meshopt_views(const PrePass& pre, GltfDocument* doc) {
  const tinygltf::Model& m = doc->model;
  const uint64_t budget = std::min<uint64_t>(kMaxFileBytes, kMaxDecodedRatio * doc->file_bytes + kDecodedAllowance);
  uint64_t decoded = 0;
  for (const auto& [index, mv] : pre.meshopt_views) {
    const std::string what = fmt::format("{}: buffer view {}", doc->path, index);
    if (index >= m.bufferViews.size()) continue;
    const tinygltf::BufferView& bv = m.bufferViews[index];
    if (mv.buffer >= m.buffers.size() || pre.fallback_lengths.count(mv.buffer)) {
      return Corrupt("{}: EXT_meshopt_compression reads buffer {}, which {}", what, mv.buffer,
                     mv.buffer >= m.buffers.size() ? "does not exist" : "is a fallback buffer without data");
    }
    const std::vector<unsigned char>& src = m.buffers[mv.buffer].data;
    if (mv.byte_offset > src.size() || mv.byte_length > src.size() - mv.byte_offset) {
      return Corrupt("{}: EXT_meshopt_compression's {} bytes at offset {} overrun buffer {} of {} bytes", what,
                     mv.byte_length, mv.byte_offset, mv.buffer, src.size());
    }
    const std::optional<uint64_t> size = checked_mul(mv.count, mv.byte_stride);
    if (!size || *size != bv.byteLength) {
      return Corrupt("{}: EXT_meshopt_compression has {} elements of {} bytes for a view of {} bytes", what, mv.count,
                     mv.byte_stride, bv.byteLength);
    }
    if (bv.byteStride != 0 && bv.byteStride != mv.byte_stride) {
      return Corrupt("{}: byteStride {} differs from EXT_meshopt_compression's {}", what, bv.byteStride,
                     mv.byte_stride);
    }
    if (auto f = pre.fallback_lengths.find(size_t(bv.buffer)); f != pre.fallback_lengths.end()) {
      if (bv.byteOffset > f->second || bv.byteLength > f->second - bv.byteOffset) {
        return Corrupt("{} ({} bytes at offset {}) overruns fallback buffer {} of {} bytes", what, bv.byteLength,
                       bv.byteOffset, bv.buffer, f->second);
      }
    }
    if (*size > budget - decoded) {
      return LimitExceeded("{}: EXT_meshopt_compression views decode to more than {} bytes for a file of {}", what,
                           budget, doc->file_bytes);
    }
    decoded += *size;
    std::vector<uint8_t> out(*size);
    MESHSEQ_RETURN_IF_ERROR(meshopt_decode({src.data() + mv.byte_offset, mv.byte_length}, mv.count, mv.byte_stride,
                                           mv.mode, mv.filter, out, what));
    doc->decoded_views[static_cast<int>(index)] = std::move(out);
  }
  for (size_t i = 0; i < m.bufferViews.size(); ++i) {
    const int b = m.bufferViews[i].buffer;
    if (pre.fallback_lengths.count(size_t(b)) && !doc->decoded_views.count(static_cast<int>(i))) {
      return Corrupt("{}: buffer view {} lies in buffer {}, a fallback without data, and is not compressed", doc->path,
                     i, b);
    }
  }
  return {};
}

}  // namespace

int gltf_component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;
  }
}

namespace {

// Dense elements of one component type: the type chosen once, not per value
// (frames of morph targets are read this way).
template <typename T>
void read_dense(const uint8_t* data, size_t stride, size_t n, int components, float scale, bool clamp, float* out) {
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = data + i * stride;
    for (int c = 0; c < components; ++c) {
      T v;
      std::memcpy(&v, p + sizeof(T) * size_t(c), sizeof(T));
      float f = static_cast<float>(v);
      if (scale != 1.0f) f = f / scale;
      out[i * size_t(components) + size_t(c)] = clamp ? std::fmax(f, -1.0f) : f;
    }
  }
}

}  // namespace

void AccessorView::read_floats(size_t first, size_t n, float* out) const {
  const int cs = gltf_component_size(component_type);
  const uint8_t* at = data ? data + first * stride : nullptr;
  switch (data ? component_type : -1) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      read_dense<float>(at, stride, n, components, 1.0f, false, out);
      break;
    case TINYGLTF_COMPONENT_TYPE_BYTE:
      read_dense<int8_t>(at, stride, n, components, normalized ? 127.0f : 1.0f, normalized, out);
      break;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
      read_dense<int16_t>(at, stride, n, components, normalized ? 32767.0f : 1.0f, normalized, out);
      break;
    default:
      for (size_t i = 0; i < n; ++i) {
        for (int c = 0; c < components; ++c) {
          out[i * components + c] =
              data ? read_float(data + (first + i) * stride + size_t(c) * cs, component_type, normalized) : 0.0f;
        }
      }
  }
  const size_t isize = size_t(gltf_component_size(sparse_index_type));
  for (size_t s = 0; s < sparse_count; ++s) {
    const size_t index = read_uint(sparse_indices + s * isize, sparse_index_type);
    if (index < first || index >= first + n) continue;
    for (int c = 0; c < components; ++c) {
      out[(index - first) * components + c] =
          read_float(sparse_values + s * element_bytes() + size_t(c) * cs, component_type, normalized);
    }
  }
}

uint32_t AccessorView::read_index(size_t i) const { return read_uint(data + i * stride, component_type); }

StatusOr<const uint8_t*> GltfChecker::view_bytes(int index, uint64_t offset, uint64_t length,
                                                 const std::string& what) const {
  if (index < 0 || size_t(index) >= m_.bufferViews.size()) {
    return Corrupt("{}: {}: buffer view {} does not exist", path_, what, index);
  }
  const tinygltf::BufferView& v = m_.bufferViews[size_t(index)];
  const uint8_t* base = nullptr;
  if (auto d = doc_.decoded_views.find(index); d != doc_.decoded_views.end()) {
    base = d->second.data();  // its length is the view's (checked when decoded)
  } else {
    if (v.buffer < 0 || size_t(v.buffer) >= m_.buffers.size()) {
      return Corrupt("{}: buffer view {}: buffer {} does not exist", path_, index, v.buffer);
    }
    const auto& data = m_.buffers[size_t(v.buffer)].data;
    if (v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset) {
      return Corrupt("{}: buffer view {} ({} bytes at offset {}) overruns buffer {} of {} bytes", path_, index,
                     v.byteLength, v.byteOffset, v.buffer, data.size());
    }
    base = data.data() + v.byteOffset;
  }
  if (offset > v.byteLength || length > v.byteLength - offset) {
    return Corrupt("{}: {}: needs {} bytes at offset {} of buffer view {}, which has {}", path_, what, length, offset,
                   index, v.byteLength);
  }
  return base + offset;
}

StatusOr<AccessorView> GltfChecker::accessor(int index, int type, std::initializer_list<int> component_types,
                                             const std::string& what) const {
  if (index < 0 || size_t(index) >= m_.accessors.size()) {
    return Corrupt("{}: {}: accessor {} does not exist", path_, what, index);
  }
  const tinygltf::Accessor& a = m_.accessors[size_t(index)];
  const std::string name = fmt::format("accessor {} ({})", index, what);
  if (a.type != type) return Corrupt("{}: {}: type {} is not the expected {}", path_, name, a.type, type);
  bool allowed = false;
  for (int t : component_types) allowed |= t == a.componentType;
  if (!allowed) {
    return Unsupported("{}: {}: component type {} not handled here", path_, name, a.componentType);
  }
  AccessorView view;
  view.count = a.count;
  view.components = type == TINYGLTF_TYPE_VEC3 ? 3 : type == TINYGLTF_TYPE_VEC4 ? 4 : 1;
  view.component_type = a.componentType;
  view.normalized = a.normalized;
  const size_t element = view.element_bytes();
  if (a.bufferView >= 0) {
    if (size_t(a.bufferView) >= m_.bufferViews.size()) {
      return Corrupt("{}: {}: buffer view {} does not exist", path_, name, a.bufferView);
    }
    const tinygltf::BufferView& bv = m_.bufferViews[size_t(a.bufferView)];
    view.stride = bv.byteStride ? bv.byteStride : element;
    if (view.stride < element) {
      return Corrupt("{}: {}: byte stride {} is smaller than an element ({} bytes)", path_, name, view.stride, element);
    }
    uint64_t span = 0;
    if (a.count > 0) {
      const std::optional<uint64_t> steps = checked_mul(a.count - 1, view.stride);
      if (!steps || *steps > UINT64_MAX - element) {
        return Corrupt("{}: {}: {} elements overflow", path_, name, a.count);
      }
      span = *steps + element;
    }
    MESHSEQ_ASSIGN_OR_RETURN(view.data, view_bytes(a.bufferView, a.byteOffset, span, name));
  }
  if (a.sparse.isSparse) {
    const auto& s = a.sparse;
    if (s.count < 1 || size_t(s.count) > a.count) {
      return Corrupt("{}: {}: sparse count {} for {} elements", path_, name, s.count, a.count);
    }
    view.sparse_count = size_t(s.count);
    view.sparse_index_type = s.indices.componentType;
    const int isize = gltf_component_size(s.indices.componentType);
    if (isize == 0 || s.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
        s.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ||
        s.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
      return Corrupt("{}: {}: sparse index type {}", path_, name, s.indices.componentType);
    }
    if (s.indices.byteOffset < 0 || s.values.byteOffset < 0) {
      return Corrupt("{}: {}: negative sparse byte offset", path_, name);
    }
    MESHSEQ_ASSIGN_OR_RETURN(view.sparse_indices, view_bytes(s.indices.bufferView, uint64_t(s.indices.byteOffset),
                                                             uint64_t(s.count) * isize, name + " sparse indices"));
    MESHSEQ_ASSIGN_OR_RETURN(view.sparse_values, view_bytes(s.values.bufferView, uint64_t(s.values.byteOffset),
                                                            uint64_t(s.count) * element, name + " sparse values"));
    for (size_t i = 0; i < view.sparse_count; ++i) {
      const uint32_t at = read_uint(view.sparse_indices + i * size_t(isize), view.sparse_index_type);
      if (at >= a.count) {
        return Corrupt("{}: {}: sparse index {} beyond its {} elements", path_, name, at, a.count);
      }
    }
  }
  return view;
}

StatusOr<GltfDocument> load_gltf_document(const std::string& path, bool binary, std::vector<uint8_t> bytes) {
  if (bytes.size() > kMaxFileBytes) {
    return LimitExceeded("{}: {} bytes, beyond the 4 GiB glTF readers take", path, bytes.size());
  }
  uint32_t json_length = static_cast<uint32_t>(bytes.size());
  if (binary) MESHSEQ_RETURN_IF_ERROR(check_glb(path, bytes, &json_length));
  GltfDocument doc;
  doc.path = path;
  const uint64_t original_bytes = bytes.size();
  PrePass pre;
  {
    const auto* text = reinterpret_cast<const char*>(bytes.data() + (binary ? 20 : 0));
    json root = json::parse(text, text + json_length, nullptr, false);
    if (root.is_discarded()) return Corrupt("{}: invalid glTF: the JSON does not parse", path);
    MESHSEQ_RETURN_IF_ERROR(pre_pass(path, binary, &root, &pre));
    if (pre.patched) bytes = rebuild(root, binary, bytes, json_length);
  }
  FileAccess access;
  std::string err, warn;
  bool ok = false;
  try {
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(&skip_image, nullptr);
    loader.SetFsCallbacks({&fs_exists, &fs_expand, &fs_read, &fs_write, &access});
    const std::string base_dir = fs::path(path).parent_path().string();
    if (binary) {
      ok = loader.LoadBinaryFromMemory(&doc.model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()),
                                       base_dir);
    } else {
      ok = loader.LoadASCIIFromString(&doc.model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                      static_cast<unsigned int>(bytes.size()), base_dir);
    }
  } catch (const std::exception& e) {
    return Corrupt("{}: invalid glTF: {}", path, e.what());
  } catch (...) {
    return Corrupt("{}: invalid glTF", path);
  }
  if (!ok) return Corrupt("{}: invalid glTF: {}", path, one_line(err.empty() ? warn : err));
  doc.file_bytes = original_bytes + access.bytes;
  MESHSEQ_RETURN_IF_ERROR(decode_meshopt_views(pre, &doc));
  return doc;
}

// ---------------------------------------------------------------------------
// Animation.

StatusOr<Track> load_track(const GltfChecker& check, const tinygltf::Animation& animation, int sampler, int type,
                           size_t width, const std::string& what) {
  if (sampler < 0 || size_t(sampler) >= animation.samplers.size()) {
    return Corrupt("{}: animation channel uses sampler {}, which does not exist", what, sampler);
  }
  const tinygltf::AnimationSampler& s = animation.samplers[size_t(sampler)];
  Track track;
  track.width = width;
  if (s.interpolation == "CUBICSPLINE") {
    track.interpolation = Track::Interpolation::kCubic;
  } else if (s.interpolation == "STEP") {
    track.interpolation = Track::Interpolation::kStep;
  } else if (!s.interpolation.empty() && s.interpolation != "LINEAR") {
    return Unsupported("{}: interpolation \"{}\"", what, s.interpolation);
  }
  MESHSEQ_ASSIGN_OR_RETURN(AccessorView times,
                           check.accessor(s.input, TINYGLTF_TYPE_SCALAR, {TINYGLTF_COMPONENT_TYPE_FLOAT}, "key times"));
  MESHSEQ_ASSIGN_OR_RETURN(track.values,
                           check.accessor(s.output, type,
                                          {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                           TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_COMPONENT_TYPE_BYTE,
                                           TINYGLTF_COMPONENT_TYPE_SHORT},
                                          type == TINYGLTF_TYPE_SCALAR ? "weights" : "animated transform"));
  track.values.normalized |= track.values.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT;  // always, for outputs
  const size_t keys = times.count;
  if (keys == 0) return Corrupt("{}: the animation has no key", what);
  if (keys > UINT32_MAX) return LimitExceeded("{}: more than 2^32 key times", what);
  const size_t per_key = (track.interpolation == Track::Interpolation::kCubic ? 3 : 1) * width;
  const size_t per_element = size_t(track.values.components);
  const std::optional<uint64_t> need = checked_mul(keys, per_key);
  if (!need || *need != track.values.count * per_element) {
    if (type == TINYGLTF_TYPE_SCALAR) {
      return Corrupt("{}: the weights accessor has {} values, {} keys x {} morph targets need {}", what,
                     track.values.count, keys, width, need ? *need : 0);
    }
    return Corrupt("{}: the output accessor has {} values for {} keys", what, track.values.count * per_element, keys);
  }
  track.times.resize(keys);
  times.read_floats(0, keys, track.times.data());
  for (size_t k = 0; k < keys; ++k) {
    if (!std::isfinite(track.times[k]) || (k > 0 && !(track.times[k] > track.times[k - 1]))) {
      return Corrupt("{}: key time {} is {} (times must be finite and increasing)", what, k, track.times[k]);
    }
  }
  return track;
}

namespace {

// Spherical interpolation of unit quaternions (x y z w) into `q0`, along the
// shorter arc, as viewers do; nearly parallel ones interpolate linearly.
void slerp(float* q0, const float* q1, float u) {
  double a[4], b[4], dot = 0.0;
  for (int i = 0; i < 4; ++i) {
    a[i] = q0[i];
    b[i] = q1[i];
    dot += a[i] * b[i];
  }
  if (dot < 0.0) {
    dot = -dot;
    for (double& x : b) x = -x;
  }
  double wa = 1.0 - u, wb = u;
  if (dot < 0.9995) {
    const double theta = std::acos(std::min(dot, 1.0));
    wa = std::sin((1.0 - u) * theta) / std::sin(theta);
    wb = std::sin(u * theta) / std::sin(theta);
  }
  double n = 0.0;
  for (int i = 0; i < 4; ++i) {
    a[i] = wa * a[i] + wb * b[i];
    n += a[i] * a[i];
  }
  n = n > 0.0 ? std::sqrt(n) : 1.0;
  for (int i = 0; i < 4; ++i) q0[i] = static_cast<float>(a[i] / n);
}

}  // namespace

void Track::sample(float t, float* out) const {
  const size_t keys = times.size();
  const bool cubic = interpolation == Interpolation::kCubic;
  const size_t stride = cubic ? 3 * width : width;
  const size_t offset = cubic ? width : 0;  // the value within (in-tangent, value, out-tangent)
  const size_t components = size_t(values.components);
  // The key at or before t, clamped.
  const size_t k = static_cast<size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin());
  const auto read = [&](size_t key, size_t part, float* dst) {
    values.read_floats((key * stride + part) / components, width / components, dst);
  };
  if (k == 0 || k >= keys || interpolation == Interpolation::kStep) {
    read(k == 0 ? 0 : k - 1, offset, out);
    return;
  }
  const size_t k0 = k - 1, k1 = k;
  const float dt = times[k1] - times[k0];
  const float u = (t - times[k0]) / dt;
  std::vector<float> a(width);
  read(k0, offset, out);
  if (u == 0.0f) return;  // at a key: its value, whatever the next one holds
  read(k1, offset, a.data());
  if (quaternion && !cubic) {
    slerp(out, a.data(), u);
    return;
  }
  if (!cubic) {
    for (size_t i = 0; i < width; ++i) out[i] = out[i] + u * (a[i] - out[i]);
    return;
  }
  // Cubic Hermite with the out-tangent of k0 and the in-tangent of k1, each
  // scaled by the key interval (the spec's formula).
  std::vector<float> out_tangent(width), in_tangent(width);
  read(k0, 2 * width, out_tangent.data());
  read(k1, 0, in_tangent.data());
  const float u2 = u * u, u3 = u2 * u;
  for (size_t i = 0; i < width; ++i) {
    out[i] = (2 * u3 - 3 * u2 + 1) * out[i] + (u3 - 2 * u2 + u) * dt * out_tangent[i] + (-2 * u3 + 3 * u2) * a[i] +
             (u3 - u2) * dt * in_tangent[i];
  }
}

Matrix4 identity_matrix() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

Matrix4 multiply(const Matrix4& a, const Matrix4& b) {
  Matrix4 c{};
  for (int col = 0; col < 4; ++col) {
    for (int row = 0; row < 4; ++row) {
      double s = 0.0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[col * 4 + k];
      c[col * 4 + row] = s;
    }
  }
  return c;
}

bool is_identity(const Matrix4& m) { return m == identity_matrix(); }

Matrix4 trs_matrix(const std::array<double, 3>& t, const std::array<double, 4>& r, const std::array<double, 3>& s) {
  const double x = r[0], y = r[1], z = r[2], w = r[3];
  Matrix4 m = {1 - 2 * (y * y + z * z),
               2 * (x * y + z * w),
               2 * (x * z - y * w),
               0,
               2 * (x * y - z * w),
               1 - 2 * (x * x + z * z),
               2 * (y * z + x * w),
               0,
               2 * (x * z + y * w),
               2 * (y * z - x * w),
               1 - 2 * (x * x + y * y),
               0,
               t[0],
               t[1],
               t[2],
               1};
  for (int col = 0; col < 3; ++col) {
    for (int row = 0; row < 3; ++row) m[col * 4 + row] *= s[col];
  }
  return m;
}

}  // namespace meshseq::io::internal
