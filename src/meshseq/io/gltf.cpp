// glTF 2.0 morph-target animation (.gltf with data-URI or external buffers,
// .glb), through tinygltf.
//
// Read: the first primitive of the first mesh (TRIANGLES; POSITION and
// indices) is the base; its morph targets hold POSITION deltas; the first
// animation channel driving the weights of a node of that mesh gives the
// frames: one frame per key time, positions = base + sum_j w_j * delta_j in
// float32, with the weights of that key (LINEAR, STEP and CUBICSPLINE agree at
// key times). Without such an animation the file is one frame, with the
// mesh's default weights. The whole file is in memory (tinygltf decodes it);
// frames are evaluated one at a time from the accessors.
//
// Write: one morph target per frame (frame 0 included), a STEP weights
// animation with weight 1 on target k at time k / fps (25 fps when the rate
// is unknown), default mesh weights selecting target 0, and the base chosen
// by make_exact_morph_targets() so that float(base + delta_k) is frame k bit
// for bit. The output is built in memory and written at finish().
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "meshseq/core/byte_io.h"
#include "meshseq/core/file.h"
#include "meshseq/io/gltf_exact.h"
#include "meshseq/io/io_internal.h"
#include "meshseq/version.h"

namespace meshseq::io::internal {

namespace {

namespace fs = std::filesystem;

// tinygltf takes lengths as unsigned int, and GLB stores a uint32 length.
constexpr uint64_t kMaxFileBytes = 0xFFFFFFFFull;

// ---------------------------------------------------------------------------
// Accessors, validated against their buffers once; then read without checks.

int component_size(int type) {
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

// A float, or a normalized integer (allowed for weights) mapped to [-1, 1].
float read_float(const uint8_t* p, int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return p[0] / 255.0f;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return static_cast<float>(read_uint(p, type)) / 65535.0f;
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return std::fmax(v / 127.0f, -1.0f);
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return std::fmax(v / 32767.0f, -1.0f);
    }
    default:
      return 0.0f;
  }
}

struct AccessorView {
  size_t count = 0;
  int components = 1;
  int component_type = TINYGLTF_COMPONENT_TYPE_FLOAT;
  const uint8_t* data = nullptr;  // nullptr: zeros (then maybe sparse values)
  size_t stride = 0;
  size_t sparse_count = 0;
  const uint8_t* sparse_indices = nullptr;
  int sparse_index_type = 0;
  const uint8_t* sparse_values = nullptr;

  size_t element_bytes() const { return size_t(component_size(component_type)) * components; }

  // Elements [first, first + n) as floats, components interleaved.
  void read_floats(size_t first, size_t n, float* out) const {
    const int cs = component_size(component_type);
    for (size_t i = 0; i < n; ++i) {
      for (int c = 0; c < components; ++c) {
        out[i * components + c] =
            data ? read_float(data + (first + i) * stride + size_t(c) * cs, component_type) : 0.0f;
      }
    }
    const size_t isize = size_t(component_size(sparse_index_type));
    for (size_t s = 0; s < sparse_count; ++s) {
      const size_t index = read_uint(sparse_indices + s * isize, sparse_index_type);
      if (index < first || index >= first + n) continue;
      for (int c = 0; c < components; ++c) {
        out[(index - first) * components + c] =
            read_float(sparse_values + s * element_bytes() + size_t(c) * cs, component_type);
      }
    }
  }
  uint32_t read_index(size_t i) const {
    return read_uint(data + i * stride, component_type);  // indices are never sparse here
  }
};

class GltfChecker {
 public:
  GltfChecker(const tinygltf::Model& model, const std::string& path) : m_(model), path_(path) {}

  // The bytes [offset, offset + length) of buffer view `index`.
  StatusOr<const uint8_t*> view_bytes(int index, uint64_t offset, uint64_t length, size_t* view_length,
                                      const std::string& what) const {
    if (index < 0 || size_t(index) >= m_.bufferViews.size()) {
      return Corrupt("{}: {}: buffer view {} does not exist", path_, what, index);
    }
    const tinygltf::BufferView& v = m_.bufferViews[size_t(index)];
    if (v.buffer < 0 || size_t(v.buffer) >= m_.buffers.size()) {
      return Corrupt("{}: buffer view {}: buffer {} does not exist", path_, index, v.buffer);
    }
    const auto& data = m_.buffers[size_t(v.buffer)].data;
    if (v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset) {
      return Corrupt("{}: buffer view {} ({} bytes at offset {}) overruns buffer {} of {} bytes", path_, index,
                     v.byteLength, v.byteOffset, v.buffer, data.size());
    }
    if (offset > v.byteLength || length > v.byteLength - offset) {
      return Corrupt("{}: {}: needs {} bytes at offset {} of buffer view {}, which has {}", path_, what, length, offset,
                     index, v.byteLength);
    }
    if (view_length) *view_length = v.byteLength;
    return data.data() + v.byteOffset + offset;
  }

  StatusOr<AccessorView> accessor(int index, int type, std::initializer_list<int> component_types,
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
    view.components = type == TINYGLTF_TYPE_VEC3 ? 3 : 1;
    view.component_type = a.componentType;
    const size_t element = view.element_bytes();
    if (a.bufferView >= 0) {
      if (size_t(a.bufferView) >= m_.bufferViews.size()) {
        return Corrupt("{}: {}: buffer view {} does not exist", path_, name, a.bufferView);
      }
      const tinygltf::BufferView& bv = m_.bufferViews[size_t(a.bufferView)];
      view.stride = bv.byteStride ? bv.byteStride : element;
      if (view.stride < element) {
        return Corrupt("{}: {}: byte stride {} is smaller than an element ({} bytes)", path_, name, view.stride,
                       element);
      }
      uint64_t span = 0;
      if (a.count > 0) {
        const std::optional<uint64_t> steps = checked_mul(a.count - 1, view.stride);
        if (!steps || *steps > UINT64_MAX - element) {
          return Corrupt("{}: {}: {} elements overflow", path_, name, a.count);
        }
        span = *steps + element;
      }
      MESHSEQ_ASSIGN_OR_RETURN(view.data, view_bytes(a.bufferView, a.byteOffset, span, nullptr, name));
    }
    if (a.sparse.isSparse) {
      const auto& s = a.sparse;
      if (s.count < 1 || size_t(s.count) > a.count) {
        return Corrupt("{}: {}: sparse count {} for {} elements", path_, name, s.count, a.count);
      }
      view.sparse_count = size_t(s.count);
      view.sparse_index_type = s.indices.componentType;
      const int isize = component_size(s.indices.componentType);
      if (isize == 0 || s.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
          s.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ||
          s.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
        return Corrupt("{}: {}: sparse index type {}", path_, name, s.indices.componentType);
      }
      if (s.indices.byteOffset < 0 || s.values.byteOffset < 0) {
        return Corrupt("{}: {}: negative sparse byte offset", path_, name);
      }
      MESHSEQ_ASSIGN_OR_RETURN(view.sparse_indices,
                               view_bytes(s.indices.bufferView, uint64_t(s.indices.byteOffset),
                                          uint64_t(s.count) * isize, nullptr, name + " sparse indices"));
      MESHSEQ_ASSIGN_OR_RETURN(view.sparse_values,
                               view_bytes(s.values.bufferView, uint64_t(s.values.byteOffset),
                                          uint64_t(s.count) * element, nullptr, name + " sparse values"));
      for (size_t i = 0; i < view.sparse_count; ++i) {
        const uint32_t at = read_uint(view.sparse_indices + i * size_t(isize), view.sparse_index_type);
        if (at >= a.count) {
          return Corrupt("{}: {}: sparse index {} beyond its {} elements", path_, name, at, a.count);
        }
      }
    }
    return view;
  }

 private:
  const tinygltf::Model& m_;
  const std::string& path_;
};

// ---------------------------------------------------------------------------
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
// byte offsets.
Status check_glb(const std::string& path, std::span<const uint8_t> bytes) {
  ByteReader r(bytes);
  uint32_t magic = 0, version = 0, length = 0, json_length = 0, json_type = 0;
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
  if (!(r.read_le(&json_length) && r.read_le(&json_type))) {
    return Truncated("{}: truncated: no JSON chunk header at offset 12", path);
  }
  if (json_type != 0x4E4F534A) return Corrupt("{}: the chunk at offset 12 is not JSON", path);
  if (json_length > r.remaining()) {
    return Truncated("{}: truncated: the JSON chunk at offset 20 needs {} bytes, {} remain", path, json_length,
                     r.remaining());
  }
  (void)r.skip(json_length);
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

// ---------------------------------------------------------------------------
// Reader.

class GltfSource final : public FormatSource {
 public:
  GltfSource(std::string path, uint64_t bytes) : path_(std::move(path)), bytes_(bytes) {}

  Status load(tinygltf::Model model, const SourceOptions& options) {
    model_ = std::move(model);
    const GltfChecker check(model_, path_);
    if (!model_.extensionsRequired.empty()) {
      std::string list;
      for (const auto& e : model_.extensionsRequired) list += (list.empty() ? "" : ", ") + e;
      return Unsupported("{}: requires the glTF extension(s) {}, not supported", path_, list);
    }
    if (model_.meshes.empty()) return Corrupt("{}: no mesh", path_);
    const tinygltf::Mesh& mesh = model_.meshes[0];
    if (mesh.primitives.empty()) return Corrupt("{}: mesh 0 has no primitive", path_);
    if (model_.meshes.size() > 1 || mesh.primitives.size() > 1) {
      emit_note(options, fmt::format("{}: reading primitive 0 of mesh 0 only ({} meshes, {} "
                                     "primitives in mesh 0)",
                                     path_, model_.meshes.size(), mesh.primitives.size()));
    }
    const tinygltf::Primitive& prim = mesh.primitives[0];
    if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES) {
      return Unsupported("{}: mesh 0 primitive 0 has mode {} (only TRIANGLES, 4, is read)", path_, prim.mode);
    }
    auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) return Corrupt("{}: mesh 0 primitive 0 has no POSITION", path_);
    MESHSEQ_ASSIGN_OR_RETURN(AccessorView positions, check.accessor(pos->second, TINYGLTF_TYPE_VEC3,
                                                                    {TINYGLTF_COMPONENT_TYPE_FLOAT}, "POSITION"));
    if (positions.count > UINT32_MAX) return LimitExceeded("{}: more than 2^32 vertices", path_);
    const uint32_t v = static_cast<uint32_t>(positions.count);
    base_.resize(size_t{v} * 3);
    positions.read_floats(0, v, base_.data());
    MESHSEQ_RETURN_IF_ERROR(load_triangles(check, prim, v));
    for (size_t j = 0; j < prim.targets.size(); ++j) {
      auto t = prim.targets[j].find("POSITION");
      if (t == prim.targets[j].end()) {
        targets_.emplace_back();  // no POSITION: a zero delta
        continue;
      }
      MESHSEQ_ASSIGN_OR_RETURN(AccessorView delta,
                               check.accessor(t->second, TINYGLTF_TYPE_VEC3, {TINYGLTF_COMPONENT_TYPE_FLOAT},
                                              fmt::format("morph target {} POSITION", j)));
      if (delta.count != v) {
        return Corrupt("{}: morph target {} has {} positions for {} vertices", path_, j, delta.count, v);
      }
      targets_.push_back(delta);
    }
    info_.vertex_count = v;
    MESHSEQ_RETURN_IF_ERROR(load_weights(check, mesh));
    delta_.resize(base_.size());
    weights_row_.resize(targets_.size());
    return {};
  }

  const SequenceInfo& info() const override { return info_; }
  const Connectivity* connectivity() const override { return &connectivity_; }
  std::string frame_location(uint32_t index) const override { return fmt::format("{}: frame {}", path_, index); }
  uint64_t input_bytes() const override { return bytes_; }

  Status read_frame(uint32_t index, std::span<float> xyz) override {
    std::copy(base_.begin(), base_.end(), xyz.begin());
    const size_t t = targets_.size();
    if (t == 0) return {};
    if (animated_) {
      weights_.read_floats(size_t{index} * weights_per_key_ + weights_offset_, t, weights_row_.data());
    } else {
      weights_row_ = static_weights_;
    }
    for (size_t j = 0; j < t; ++j) {
      const float w = weights_row_[j];
      if (!std::isfinite(w)) {
        return Corrupt("{}: weight of morph target {} is not finite", frame_location(index), j);
      }
      // Skipping zero weights keeps a one-hot frame exact: base + 1 * delta.
      if (w == 0.0f || (!targets_[j].data && !targets_[j].sparse_count)) continue;
      targets_[j].read_floats(0, info_.vertex_count, delta_.data());
      for (size_t i = 0; i < xyz.size(); ++i) xyz[i] = xyz[i] + w * delta_[i];
    }
    return {};
  }

 private:
  Status load_triangles(const GltfChecker& check, const tinygltf::Primitive& prim, uint32_t v) {
    connectivity_.vertex_count = v;
    if (prim.indices < 0) {
      if (v % 3 != 0) {
        return Corrupt("{}: {} vertices without indices do not make triangles", path_, v);
      }
      for (uint32_t i = 0; i < v; i += 3) connectivity_.triangles.push_back({i, i + 1, i + 2});
      return {};
    }
    MESHSEQ_ASSIGN_OR_RETURN(AccessorView indices, check.accessor(prim.indices, TINYGLTF_TYPE_SCALAR,
                                                                  {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                                                   TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                                                                   TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT},
                                                                  "indices"));
    if (indices.count % 3 != 0) {
      return Corrupt("{}: {} indices do not make triangles", path_, indices.count);
    }
    if (!indices.data || indices.sparse_count) {
      return Unsupported("{}: indices without a buffer view, or sparse", path_);
    }
    connectivity_.triangles.resize(indices.count / 3);
    for (size_t i = 0; i < indices.count; ++i) {
      const uint32_t index = indices.read_index(i);
      if (index >= v) {
        return Corrupt("{}: index {} (triangle {}) is {}, beyond the {} vertices", path_, i, i / 3 + 1, index, v);
      }
      connectivity_.triangles[i / 3][i % 3] = index;
    }
    return {};
  }

  Status load_weights(const GltfChecker& check, const tinygltf::Mesh& mesh) {
    const size_t t = targets_.size();
    const tinygltf::AnimationChannel* channel = nullptr;
    const tinygltf::Animation* animation = nullptr;
    for (const auto& a : model_.animations) {
      for (const auto& c : a.channels) {
        if (c.target_path == "weights" && c.target_node >= 0 && size_t(c.target_node) < model_.nodes.size() &&
            model_.nodes[size_t(c.target_node)].mesh == 0) {
          channel = &c;
          animation = &a;
          break;
        }
      }
      if (channel) break;
    }
    if (!channel || t == 0) {
      // A still mesh: one frame with the default weights.
      info_.frame_count = 1;
      static_weights_.assign(t, 0.0f);
      if (!mesh.weights.empty()) {
        if (mesh.weights.size() != t) {
          return Corrupt("{}: mesh 0 has {} default weights for {} morph targets", path_, mesh.weights.size(), t);
        }
        for (size_t j = 0; j < t; ++j) static_weights_[j] = static_cast<float>(mesh.weights[j]);
      }
      return {};
    }
    if (channel->sampler < 0 || size_t(channel->sampler) >= animation->samplers.size()) {
      return Corrupt("{}: animation channel uses sampler {}, which does not exist", path_, channel->sampler);
    }
    const tinygltf::AnimationSampler& sampler = animation->samplers[size_t(channel->sampler)];
    MESHSEQ_ASSIGN_OR_RETURN(AccessorView times, check.accessor(sampler.input, TINYGLTF_TYPE_SCALAR,
                                                                {TINYGLTF_COMPONENT_TYPE_FLOAT}, "key times"));
    MESHSEQ_ASSIGN_OR_RETURN(weights_,
                             check.accessor(sampler.output, TINYGLTF_TYPE_SCALAR,
                                            {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_COMPONENT_TYPE_BYTE,
                                             TINYGLTF_COMPONENT_TYPE_SHORT},
                                            "weights"));
    const size_t keys = times.count;
    if (keys == 0) return Corrupt("{}: the weights animation has no key", path_);
    if (keys > UINT32_MAX) return LimitExceeded("{}: more than 2^32 key times", path_);
    if (sampler.interpolation == "CUBICSPLINE") {
      weights_per_key_ = 3 * t;  // in-tangents, values, out-tangents
      weights_offset_ = t;
    } else if (sampler.interpolation.empty() || sampler.interpolation == "LINEAR" || sampler.interpolation == "STEP") {
      weights_per_key_ = t;
      weights_offset_ = 0;
    } else {
      return Unsupported("{}: interpolation \"{}\"", path_, sampler.interpolation);
    }
    const std::optional<uint64_t> need = checked_mul(keys, weights_per_key_);
    if (!need || *need != weights_.count) {
      return Corrupt("{}: the weights accessor has {} values, {} keys x {} morph targets need {}", path_,
                     weights_.count, keys, t, need ? *need : 0);
    }
    std::vector<float> key_times(keys);
    times.read_floats(0, keys, key_times.data());
    animated_ = true;
    info_.frame_count = static_cast<uint32_t>(keys);
    info_.frame_rate = frame_rate_from_times(key_times);
    info_.start_time = std::isfinite(key_times[0]) ? key_times[0] : 0.0;
    return {};
  }

  std::string path_;
  uint64_t bytes_;
  tinygltf::Model model_;  // owns the buffers the accessor views point into
  SequenceInfo info_;
  Connectivity connectivity_;
  std::vector<float> base_;
  std::vector<AccessorView> targets_;
  bool animated_ = false;
  AccessorView weights_;
  size_t weights_per_key_ = 0;
  size_t weights_offset_ = 0;
  std::vector<float> static_weights_;
  std::vector<float> weights_row_;
  std::vector<float> delta_;
};

// ---------------------------------------------------------------------------
// Writer.

class GltfSink final : public FrameSink {
 public:
  GltfSink(AtomicOutput out, bool binary, const SequenceInfo& info, const Connectivity& c)
      : out_(std::move(out)), binary_(binary), info_(info), connectivity_(c) {
    frames_.reserve(info_.floats_per_frame() * info_.frame_count);  // bounded at open
  }

  Status write_frame(std::span<const float> xyz) override {
    if (written_ >= info_.frame_count) {
      return InvalidArgument("{}: more than the {} frames announced", out_.path(), info_.frame_count);
    }
    if (xyz.size() != info_.floats_per_frame()) {
      return InvalidArgument("{}: frame of {} floats, need {}", out_.path(), xyz.size(), info_.floats_per_frame());
    }
    frames_.insert(frames_.end(), xyz.begin(), xyz.end());
    ++written_;
    return {};
  }

  Status finish() override {
    if (written_ != info_.frame_count) {
      return InvalidArgument("{}: {} frames written, {} announced", out_.path(), written_, info_.frame_count);
    }
    std::string bytes;
    try {
      tinygltf::Model model = build_model();
      std::ostringstream os;
      tinygltf::TinyGLTF writer;
      if (!writer.WriteGltfSceneToStream(&model, os, !binary_, binary_)) {
        return IoError("{}: tinygltf could not serialise the model", out_.path());
      }
      bytes = std::move(os).str();
    } catch (const std::exception& e) {
      return Internal("{}: writing glTF failed: {}", out_.path(), e.what());
    }
    MESHSEQ_RETURN_IF_ERROR(out_.write(bytes.data(), bytes.size()));
    return out_.commit();
  }

 private:
  static void min_max(std::span<const float> xyz, std::vector<double>* lo, std::vector<double>* hi) {
    lo->assign(3, std::numeric_limits<double>::infinity());
    hi->assign(3, -std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < xyz.size(); ++i) {
      (*lo)[i % 3] = std::fmin((*lo)[i % 3], xyz[i]);
      (*hi)[i % 3] = std::fmax((*hi)[i % 3], xyz[i]);
    }
  }

  tinygltf::Model build_model() {
    const size_t n = info_.floats_per_frame();
    const size_t frames = info_.frame_count;
    std::vector<float> base;
    make_exact_morph_targets(frames_, n, &base);  // frames_ now holds the deltas

    tinygltf::Model m;
    m.asset.version = "2.0";
    m.asset.generator = fmt::format("meshseq {}", kVersionString);
    m.buffers.emplace_back();
    std::vector<unsigned char>& data = m.buffers[0].data;
    auto add_view = [&](const void* bytes, size_t length, int target) {
      tinygltf::BufferView v;
      v.buffer = 0;
      v.byteOffset = data.size();
      v.byteLength = length;
      v.target = target;
      const auto* p = static_cast<const unsigned char*>(bytes);
      data.insert(data.end(), p, p + length);
      m.bufferViews.push_back(v);
      return static_cast<int>(m.bufferViews.size() - 1);
    };
    auto add_accessor = [&](int view, int component, int type, size_t count, std::vector<double> lo,
                            std::vector<double> hi) {
      tinygltf::Accessor a;
      a.bufferView = view;
      a.componentType = component;
      a.type = type;
      a.count = count;
      a.minValues = std::move(lo);
      a.maxValues = std::move(hi);
      m.accessors.push_back(a);
      return static_cast<int>(m.accessors.size() - 1);
    };
    std::vector<double> lo, hi;

    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    min_max(base, &lo, &hi);
    prim.attributes["POSITION"] =
        add_accessor(add_view(base.data(), base.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                     TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, info_.vertex_count, lo, hi);
    prim.indices = add_accessor(add_view(connectivity_.triangles.data(), connectivity_.triangles.size() * 12,
                                         TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                                TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                                connectivity_.triangles.size() * 3, {}, {});
    tinygltf::Value::Array names;
    for (size_t k = 0; k < frames; ++k) {
      std::span<const float> delta(frames_.data() + k * n, n);
      min_max(delta, &lo, &hi);
      std::map<std::string, int> target;
      target["POSITION"] = add_accessor(add_view(delta.data(), n * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                        TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, info_.vertex_count, lo, hi);
      prim.targets.push_back(std::move(target));
      names.emplace_back(fmt::format("frame_{:04d}", k));
    }
    frames_ = {};  // copied into the buffer

    const double fps = info_.frame_rate > 0.0 ? info_.frame_rate : 25.0;
    std::vector<float> times(frames);
    for (size_t k = 0; k < frames; ++k) times[k] = static_cast<float>(static_cast<double>(k) / fps);
    const int time_accessor = add_accessor(add_view(times.data(), frames * 4, 0), TINYGLTF_COMPONENT_TYPE_FLOAT,
                                           TINYGLTF_TYPE_SCALAR, frames, {times.front()}, {times.back()});
    std::vector<float> weights(frames * frames, 0.0f);
    for (size_t k = 0; k < frames; ++k) weights[k * frames + k] = 1.0f;
    const int weight_accessor =
        add_accessor(add_view(weights.data(), weights.size() * 4, 0), TINYGLTF_COMPONENT_TYPE_FLOAT,
                     TINYGLTF_TYPE_SCALAR, weights.size(), {}, {});

    tinygltf::Mesh mesh;
    mesh.name = "meshseq";
    mesh.primitives.push_back(std::move(prim));
    mesh.weights.assign(frames, 0.0);
    mesh.weights[0] = 1.0;  // shown without the animation: frame 0, exact
    tinygltf::Value::Object extras;
    extras["targetNames"] = tinygltf::Value(std::move(names));
    mesh.extras = tinygltf::Value(std::move(extras));
    m.meshes.push_back(std::move(mesh));

    tinygltf::Node node;
    node.name = "meshseq";
    node.mesh = 0;
    m.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.nodes.push_back(0);
    m.scenes.push_back(scene);
    m.defaultScene = 0;

    tinygltf::Animation animation;
    animation.name = "frames";
    tinygltf::AnimationSampler sampler;
    sampler.input = time_accessor;
    sampler.output = weight_accessor;
    sampler.interpolation = "STEP";
    animation.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = 0;
    channel.target_node = 0;
    channel.target_path = "weights";
    animation.channels.push_back(channel);
    m.animations.push_back(std::move(animation));
    return m;
  }

  AtomicOutput out_;
  bool binary_;
  SequenceInfo info_;
  Connectivity connectivity_;
  std::vector<float> frames_;
  uint32_t written_ = 0;
};

}  // namespace

StatusOr<std::unique_ptr<FormatSource>> open_gltf_source(const std::string& path, bool binary,
                                                         const SourceOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_file(path, kMaxFileBytes));
  if (binary) MESHSEQ_RETURN_IF_ERROR(check_glb(path, bytes));
  FileAccess access;
  tinygltf::Model model;
  std::string err, warn;
  bool ok = false;
  try {
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(&skip_image, nullptr);
    loader.SetFsCallbacks({&fs_exists, &fs_expand, &fs_read, &fs_write, &access});
    const std::string base_dir = fs::path(path).parent_path().string();
    if (binary) {
      ok = loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()),
                                       base_dir);
    } else {
      ok = loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                      static_cast<unsigned int>(bytes.size()), base_dir);
    }
  } catch (const std::exception& e) {
    return Corrupt("{}: invalid glTF: {}", path, e.what());
  } catch (...) {
    return Corrupt("{}: invalid glTF", path);
  }
  if (!ok) return Corrupt("{}: invalid glTF: {}", path, one_line(err.empty() ? warn : err));
  auto source = std::make_unique<GltfSource>(path, bytes.size() + access.bytes);
  bytes = {};
  MESHSEQ_RETURN_IF_ERROR(source->load(std::move(model), options));
  return std::unique_ptr<FormatSource>(std::move(source));
}

StatusOr<std::unique_ptr<FrameSink>> open_gltf_sink(const std::string& path, bool binary, const SequenceInfo& info,
                                                    const Connectivity* connectivity, const SinkOptions& options) {
  if (!connectivity) {
    return InvalidArgument("{}: glTF output needs faces: give the connectivity with --mesh", path);
  }
  if (connectivity->triangles.empty()) {
    return InvalidArgument("{}: glTF output needs at least one triangle", path);
  }
  // Buffer: base and one target per frame (12 V each), indices (12 T), key
  // times (4 F) and the one-hot weights (4 F^2). glTF readers take at most
  // 4 GiB, and base64 (.gltf) adds a third.
  const uint64_t v = info.vertex_count, f = info.frame_count;
  const std::optional<uint64_t> positions = checked_mul(12 * v, f + 1);
  const std::optional<uint64_t> weights = checked_mul(4 * f, f);
  const uint64_t limit = binary ? 0xF0000000ull : 0xB0000000ull;
  if (!positions || !weights || *positions + *weights + 12 * connectivity->triangles.size() > limit) {
    return LimitExceeded(
        "{}: {} frames of {} vertices make a glTF buffer beyond the {} GiB glTF readers accept "
        "(write PC2 instead)",
        path, f, v, binary ? "3.75" : "2.75");
  }
  MESHSEQ_ASSIGN_OR_RETURN(AtomicOutput out, AtomicOutput::create(path, options.overwrite));
  return std::unique_ptr<FrameSink>(std::make_unique<GltfSink>(std::move(out), binary, info, *connectivity));
}

}  // namespace meshseq::io::internal
