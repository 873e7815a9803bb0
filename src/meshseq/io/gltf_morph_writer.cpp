// The writer of gltf_morph.h. The JSON is built with nlohmann::json rather
// than through tinygltf: the file's every byte counts in --bpvf (compact
// numbers, accessors sharing buffer views), and EXT_meshopt_compression's
// fallback buffer has no data, which tinygltf cannot write.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>

#include "meshseq/io/gltf_meshopt.h"
#include "meshseq/io/gltf_morph.h"
#include "meshseq/version.h"

namespace meshseq::io {

namespace {

using internal::MeshoptFilter;
using nlohmann::json;

constexpr int kByte = 5120, kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125, kFloat = 5126;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
// The meshopt attribute codec's largest element.
constexpr size_t kMaxMeshoptStride = 256;

template <typename T>
std::span<const uint8_t> as_bytes(const std::vector<T>& v) {
  return {reinterpret_cast<const uint8_t*>(v.data()), v.size() * sizeof(T)};
}

void pad4(std::vector<uint8_t>* b, uint8_t fill = 0) {
  while (b->size() % 4) b->push_back(fill);
}

std::string base64(std::span<const uint8_t> in) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (size_t i = 0; i < in.size(); i += 3) {
    const uint32_t n = (uint32_t{in[i]} << 16) | (i + 1 < in.size() ? uint32_t{in[i + 1]} << 8 : 0) |
                       (i + 2 < in.size() ? uint32_t{in[i + 2]} : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < in.size() ? kAlphabet[(n >> 6) & 63] : '=';
    out += i + 2 < in.size() ? kAlphabet[n & 63] : '=';
  }
  return out;
}

// Buffers, buffer views and accessors as they are added. With meshopt,
// compressed views live in the fallback buffer (1) and their streams in
// buffer 0; everything else is stored plainly in buffer 0.
class Builder {
 public:
  explicit Builder(bool meshopt) : meshopt_(meshopt) {}

  // A view of `data` (count elements of `stride` bytes); compressed when
  // meshopt is on and `compress` (mode ATTRIBUTES, or TRIANGLES for
  // `triangles`). `byte_stride` goes into the view (vertex attributes).
  int view(std::span<const uint8_t> data, size_t count, size_t stride, bool compress, int target,
           bool byte_stride = false, MeshoptFilter filter = MeshoptFilter::kNone, bool triangles = false) {
    json v;
    if (byte_stride) v["byteStride"] = stride;
    if (target) v["target"] = target;
    v["byteLength"] = data.size();
    if (meshopt_ && compress) {
      // Faces: the smaller of the triangle and the index-sequence codecs (the
      // input's face order is kept, which the triangle codec is not made for).
      std::vector<uint8_t> encoded;
      bool sequence = false;
      if (triangles) {
        encoded = internal::meshopt_encode_triangles(index_scratch_, vertex_count_);
        std::vector<uint8_t> alt = internal::meshopt_encode_index_sequence(index_scratch_, vertex_count_);
        if (alt.size() < encoded.size()) {
          encoded = std::move(alt);
          sequence = true;
        }
      } else {
        encoded = internal::meshopt_encode_attributes(data, count, stride);
      }
      json e = {{"buffer", 0},
                {"byteOffset", bin_.size()},
                {"byteLength", encoded.size()},
                {"byteStride", stride},
                {"count", count},
                {"mode", !triangles ? "ATTRIBUTES"
                         : sequence ? "INDICES"
                                    : "TRIANGLES"}};
      if (filter == MeshoptFilter::kExponential) e["filter"] = "EXPONENTIAL";
      bin_.insert(bin_.end(), encoded.begin(), encoded.end());
      pad4(&bin_);
      v["buffer"] = 1;
      v["byteOffset"] = fallback_bytes_;
      fallback_bytes_ += (data.size() + 3) / 4 * 4;
      v["extensions"]["EXT_meshopt_compression"] = std::move(e);
    } else {
      v["buffer"] = 0;
      v["byteOffset"] = bin_.size();
      bin_.insert(bin_.end(), data.begin(), data.end());
      pad4(&bin_);
    }
    views_.push_back(std::move(v));
    return static_cast<int>(views_.size() - 1);
  }

  // Triangle lists go to the TRIANGLES codec as 32-bit indices, whatever
  // the stored index size.
  void set_indices(const Connectivity& c, uint32_t vertex_count) {
    vertex_count_ = vertex_count;
    index_scratch_.clear();
    for (const Triangle& t : c.triangles) index_scratch_.insert(index_scratch_.end(), t.begin(), t.end());
  }
  const std::vector<uint32_t>& indices() const { return index_scratch_; }

  int accessor(int view, size_t byte_offset, int component, const char* type, size_t count, bool normalized = false,
               json min = nullptr, json max = nullptr) {
    json a = {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}};
    if (byte_offset) a["byteOffset"] = byte_offset;
    if (normalized) a["normalized"] = true;
    if (!min.is_null()) a["min"] = std::move(min);
    if (!max.is_null()) a["max"] = std::move(max);
    accessors_.push_back(std::move(a));
    return static_cast<int>(accessors_.size() - 1);
  }

  void finish(json* root, bool binary) {
    json buffers = json::array();
    json b0 = {{"byteLength", bin_.size()}};
    if (!binary) b0["uri"] = "data:application/octet-stream;base64," + base64(bin_);
    buffers.push_back(std::move(b0));
    if (fallback_bytes_ > 0) {
      buffers.push_back(
          {{"byteLength", fallback_bytes_}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
    }
    (*root)["buffers"] = std::move(buffers);
    (*root)["bufferViews"] = std::move(views_);
    (*root)["accessors"] = std::move(accessors_);
  }
  std::vector<uint8_t>& bin() { return bin_; }

 private:
  bool meshopt_;
  std::vector<uint8_t> bin_;
  uint64_t fallback_bytes_ = 0;
  json views_ = json::array();
  json accessors_ = json::array();
  std::vector<uint32_t> index_scratch_;
  uint32_t vertex_count_ = 0;
};

// A float as JSON in its shortest decimal form (read back as double, then
// float, it is the same float).
json short_float(float f) {
  const std::string text = fmt::format("{}", f);
  return std::strtod(text.c_str(), nullptr);
}

// Per-component min and max of vec3 values (as stored: raw integers for
// quantized accessors, which the core spec requires).
template <typename T>
std::pair<json, json> bounds3(std::span<const T> v) {
  std::array<double, 3> lo{}, hi{};
  for (int c = 0; c < 3; ++c) {
    lo[c] = std::numeric_limits<double>::infinity();
    hi[c] = -lo[c];
  }
  for (size_t i = 0; i < v.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], static_cast<double>(v[i]));
    hi[i % 3] = std::max(hi[i % 3], static_cast<double>(v[i]));
  }
  json a = json::array(), b = json::array();
  for (int c = 0; c < 3; ++c) {
    if (std::is_floating_point_v<T>) {
      a.push_back(short_float(static_cast<float>(lo[c])));
      b.push_back(short_float(static_cast<float>(hi[c])));
    } else {
      a.push_back(static_cast<int64_t>(lo[c]));
      b.push_back(static_cast<int64_t>(hi[c]));
    }
  }
  return {a, b};
}

// Integer vec3 values padded to 4-component elements (glTF aligns vertex
// attributes to 4 bytes), in the element type T.
template <typename T, typename S>
std::vector<T> padded_vec3(const std::vector<S>& q) {
  std::vector<T> out(q.size() / 3 * 4, 0);
  for (size_t i = 0; i < q.size() / 3; ++i) {
    for (size_t c = 0; c < 3; ++c) out[i * 4 + c] = static_cast<T>(q[3 * i + c]);
  }
  return out;
}

struct ViewSet {
  int indices = -1, base = -1, targets16 = -1, targets8 = -1, targets_float = -1, normals = -1, normal_targets = -1;
};

json number3(const std::array<double, 3>& v) {
  return json::array({short_float(static_cast<float>(v[0])), short_float(static_cast<float>(v[1])),
                      short_float(static_cast<float>(v[2]))});
}

float frame_time(uint32_t frame, double fps) { return static_cast<float>(static_cast<double>(frame) / fps); }

Status check_asset(const MorphAsset& a) {
  if (!a.connectivity || a.connectivity->triangles.empty()) return InvalidArgument("glTF output needs faces");
  if (a.ranges.empty() || a.vertex_count == 0) return InvalidArgument("glTF output: nothing to write");
  if (!(a.frame_rate > 0.0) || !std::isfinite(a.frame_rate)) return InvalidArgument("glTF output: bad frame rate");
  const size_t n = size_t{a.vertex_count} * 3;
  for (const MorphRange& r : a.ranges) {
    const size_t k = r.targets.size();
    if (r.key_frames.empty() || r.weights.size() != r.key_frames.size() * k) {
      return Internal("glTF output: range at frame {}: {} weights for {} keys x {} targets", r.first_frame,
                      r.weights.size(), r.key_frames.size(), k);
    }
    const bool quantized = a.compression != GltfCompression::kNone;
    if ((quantized ? r.base_quantized.size() : r.base.size()) != n) {
      return Internal("glTF output: range at frame {}: base of the wrong size", r.first_frame);
    }
    if (a.normals && r.base_normals.size() != n) return Internal("glTF output: base normals missing");
    for (const MorphTarget& t : r.targets) {
      const bool ok = t.bits == 32 ? t.values.size() == n : (t.bits == 8 || t.bits == 16) && t.quantized.size() == n;
      if (!ok || (t.bits == 32) == quantized || (a.normals && t.normals.size() != n)) {
        return Internal("glTF output: range at frame {}: a target of the wrong form", r.first_frame);
      }
    }
  }
  return {};
}

}  // namespace

const char* gltf_compression_name(GltfCompression c) {
  switch (c) {
    case GltfCompression::kMeshopt:
      return "meshopt";
    case GltfCompression::kQuantize:
      return "quantize";
    case GltfCompression::kNone:
      return "none";
  }
  return "unknown";
}

namespace {

// Every range's vertex data in shared views: one view per kind, each range's
// and target's accessor at its offset (fewer JSON bytes; one meshopt stream
// per kind).
void add_vertex_views(const MorphAsset& a, Builder& b, ViewSet* views) {
  const bool quantized = a.compression != GltfCompression::kNone;
  const size_t v = a.vertex_count;
  if (quantized) {
    std::vector<int16_t> base;
    for (const MorphRange& r : a.ranges) {
      const auto p = padded_vec3<int16_t>(r.base_quantized);
      base.insert(base.end(), p.begin(), p.end());
    }
    views->base = b.view(as_bytes(base), a.ranges.size() * v, 8, true, kArrayBuffer, true);
  } else {
    std::vector<float> base;
    for (const MorphRange& r : a.ranges) base.insert(base.end(), r.base.begin(), r.base.end());
    views->base = b.view(as_bytes(base), a.ranges.size() * v, 12, true, kArrayBuffer, true);
  }
  std::vector<int16_t> t16;
  std::vector<int8_t> t8;
  std::vector<float> tf;
  std::vector<uint32_t> nt;
  std::vector<int8_t> n8;
  std::vector<float> nf;
  for (const MorphRange& r : a.ranges) {
    if (a.normals && quantized) {
      std::vector<int16_t> q(r.base_normals.size());
      for (size_t i = 0; i < q.size(); ++i) q[i] = static_cast<int16_t>(std::nearbyint(r.base_normals[i] * 127.0f));
      const auto p = padded_vec3<int8_t>(q);
      n8.insert(n8.end(), p.begin(), p.end());
    } else if (a.normals) {
      nf.insert(nf.end(), r.base_normals.begin(), r.base_normals.end());
    }
    for (const MorphTarget& t : r.targets) {
      if (t.bits == 16) {
        const auto p = padded_vec3<int16_t>(t.quantized);
        t16.insert(t16.end(), p.begin(), p.end());
      } else if (t.bits == 8) {
        const auto p = padded_vec3<int8_t>(t.quantized);
        t8.insert(t8.end(), p.begin(), p.end());
      } else {
        tf.insert(tf.end(), t.values.begin(), t.values.end());
      }
      if (a.normals) {
        if (a.compression == GltfCompression::kMeshopt) {
          const std::vector<uint32_t> w = internal::encode_exp_columns(t.normals, 3);
          nt.insert(nt.end(), w.begin(), w.end());
        } else {
          const auto* p = reinterpret_cast<const uint32_t*>(t.normals.data());
          nt.insert(nt.end(), p, p + t.normals.size());
        }
      }
    }
  }
  if (!t16.empty()) views->targets16 = b.view(as_bytes(t16), t16.size() / 4, 8, true, kArrayBuffer, true);
  if (!t8.empty()) views->targets8 = b.view(as_bytes(t8), t8.size() / 4, 4, true, kArrayBuffer, true);
  if (!tf.empty()) views->targets_float = b.view(as_bytes(tf), tf.size() / 3, 12, true, kArrayBuffer, true);
  if (!n8.empty()) views->normals = b.view(as_bytes(n8), n8.size() / 4, 4, true, kArrayBuffer, true);
  if (!nf.empty()) views->normals = b.view(as_bytes(nf), nf.size() / 3, 12, true, kArrayBuffer, true);
  if (!nt.empty()) {
    views->normal_targets =
        b.view(as_bytes(nt), nt.size() / 3, 12, true, kArrayBuffer, true,
               a.compression == GltfCompression::kMeshopt ? MeshoptFilter::kExponential : MeshoptFilter::kNone);
  }
}

// The weights of one range: rows of K floats, through the EXPONENTIAL filter
// with meshopt. The attribute codec takes a key per element when 4K <= 256,
// else the largest divisor of K that fits.
int add_weights_view(const MorphAsset& a, const MorphRange& r, Builder& b) {
  const size_t k = r.targets.size();
  if (a.compression != GltfCompression::kMeshopt) {
    return b.view(as_bytes(r.weights), r.weights.size(), 4, false, 0);
  }
  const std::vector<uint32_t> words = internal::encode_exp_columns(r.weights, k);
  size_t per = k;
  while (per * 4 > kMaxMeshoptStride || k % per != 0) --per;
  return b.view(as_bytes(words), words.size() / per, per * 4, true, 0, false, MeshoptFilter::kExponential);
}

json build_meshes(const MorphAsset& a, Builder& b, const ViewSet& views, int indices) {
  const bool quantized = a.compression != GltfCompression::kNone;
  const size_t v = a.vertex_count;
  json meshes = json::array();
  size_t at16 = 0, at8 = 0, atf = 0, atn = 0;
  for (size_t ri = 0; ri < a.ranges.size(); ++ri) {
    const MorphRange& r = a.ranges[ri];
    json prim;
    prim["indices"] = indices;
    const size_t stride = quantized ? 8 : 12;
    auto [lo, hi] = quantized ? bounds3<int16_t>(r.base_quantized) : bounds3<float>(r.base);
    prim["attributes"]["POSITION"] =
        b.accessor(views.base, ri * v * stride, quantized ? kShort : kFloat, "VEC3", v, quantized, lo, hi);
    if (a.normals) {
      prim["attributes"]["NORMAL"] = quantized ? b.accessor(views.normals, ri * v * 4, kByte, "VEC3", v, true)
                                               : b.accessor(views.normals, ri * v * 12, kFloat, "VEC3", v);
    }
    json targets = json::array();
    for (const MorphTarget& t : r.targets) {
      json target;
      if (t.bits == 16) {
        auto [tlo, thi] = bounds3<int16_t>(t.quantized);
        target["POSITION"] = b.accessor(views.targets16, at16, kShort, "VEC3", v, true, tlo, thi);
        at16 += v * 8;
      } else if (t.bits == 8) {
        auto [tlo, thi] = bounds3<int16_t>(t.quantized);
        target["POSITION"] = b.accessor(views.targets8, at8, kByte, "VEC3", v, true, tlo, thi);
        at8 += v * 4;
      } else {
        auto [tlo, thi] = bounds3<float>(t.values);
        target["POSITION"] = b.accessor(views.targets_float, atf, kFloat, "VEC3", v, false, tlo, thi);
        atf += v * 12;
      }
      if (a.normals) {
        target["NORMAL"] = b.accessor(views.normal_targets, atn, kFloat, "VEC3", v);
        atn += v * 12;
      }
      targets.push_back(std::move(target));
    }
    if (!targets.empty()) prim["targets"] = std::move(targets);
    json mesh = {{"primitives", json::array({std::move(prim)})}};
    if (!r.targets.empty()) {
      json w = json::array();
      for (size_t j = 0; j < r.targets.size(); ++j) w.push_back(short_float(r.weights[j]));
      mesh["weights"] = std::move(w);
    }
    meshes.push_back(std::move(mesh));
  }
  return meshes;
}

// Nodes, scene and the animation: per range a LINEAR weights channel and,
// with several ranges, a STEP scale channel on the range's parent node.
void build_scene(const MorphAsset& a, Builder& b, json* root) {
  const bool several = a.ranges.size() > 1;
  json nodes = json::array(), scene_nodes = json::array(), samplers = json::array(), channels = json::array();
  std::vector<float> times;
  for (const MorphRange& r : a.ranges) {
    for (uint32_t f : r.key_frames) times.push_back(frame_time(f, a.frame_rate));
  }
  const int time_view = b.view(as_bytes(times), times.size(), 4, true, 0);
  size_t time_at = 0;
  for (size_t ri = 0; ri < a.ranges.size(); ++ri) {
    const MorphRange& r = a.ranges[ri];
    json node = {{"mesh", ri}};
    if (a.compression != GltfCompression::kNone) {
      node["translation"] = number3(r.translation);
      node["scale"] = number3({r.scale, r.scale, r.scale});
    }
    if (several) {
      const int mesh_node = static_cast<int>(nodes.size()) + 1;
      json parent = {{"children", json::array({mesh_node})}};
      if (ri > 0) parent["scale"] = json::array({0, 0, 0});  // shown without animation: range 0
      scene_nodes.push_back(nodes.size());
      nodes.push_back(std::move(parent));
      // Visibility: 0 before the range's first frame, 1 during its frames,
      // 0 from the next range's first frame.
      std::vector<float> vis_times, scales;
      const uint32_t end = r.first_frame + r.frame_count;
      if (ri > 0) {
        vis_times.push_back(0.0f);
        scales.insert(scales.end(), {0, 0, 0});
      }
      vis_times.push_back(frame_time(r.first_frame, a.frame_rate));
      scales.insert(scales.end(), {1, 1, 1});
      if (ri + 1 < a.ranges.size()) {
        vis_times.push_back(frame_time(end, a.frame_rate));
        scales.insert(scales.end(), {0, 0, 0});
      }
      const int tv = b.view(as_bytes(vis_times), vis_times.size(), 4, false, 0);
      const int sv = b.view(as_bytes(scales), scales.size() / 3, 12, false, 0);
      const int ta =
          b.accessor(tv, 0, kFloat, "SCALAR", vis_times.size(), false, json::array({short_float(vis_times.front())}),
                     json::array({short_float(vis_times.back())}));
      const int sa = b.accessor(sv, 0, kFloat, "VEC3", vis_times.size());
      channels.push_back({{"sampler", samplers.size()}, {"target", {{"node", mesh_node - 1}, {"path", "scale"}}}});
      samplers.push_back({{"input", ta}, {"output", sa}, {"interpolation", "STEP"}});
    } else {
      scene_nodes.push_back(nodes.size());
    }
    const int mesh_node = static_cast<int>(nodes.size());
    nodes.push_back(std::move(node));
    if (r.targets.empty()) continue;
    const size_t keys = r.key_frames.size();
    const int ta =
        b.accessor(time_view, time_at * 4, kFloat, "SCALAR", keys, false, json::array({short_float(times[time_at])}),
                   json::array({short_float(times[time_at + keys - 1])}));
    time_at += keys;
    const int wa = b.accessor(add_weights_view(a, r, b), 0, kFloat, "SCALAR", r.weights.size());
    channels.push_back({{"sampler", samplers.size()}, {"target", {{"node", mesh_node}, {"path", "weights"}}}});
    samplers.push_back({{"input", ta}, {"output", wa}, {"interpolation", "LINEAR"}});
  }
  (*root)["nodes"] = std::move(nodes);
  (*root)["scenes"] = json::array({{{"nodes", std::move(scene_nodes)}}});
  (*root)["scene"] = 0;
  if (!channels.empty()) {
    json anim = {{"samplers", std::move(samplers)}, {"channels", std::move(channels)}};
    // What a viewer does not need and meshseq's reader does: the frame grid
    // (keys may skip frames).
    anim["extras"] = {{"meshseq", {{"frames", a.frame_count}, {"frameRate", a.frame_rate}}}};
    anim["name"] = "meshseq";
    (*root)["animations"] = json::array({std::move(anim)});
  }
}

}  // namespace

StatusOr<std::vector<uint8_t>> write_morph_asset(const MorphAsset& a, bool binary) {
  MESHSEQ_RETURN_IF_ERROR(check_asset(a));
  const bool meshopt = a.compression == GltfCompression::kMeshopt;
  Builder b(meshopt);
  ViewSet views;
  // Faces: 16-bit indices where they fit.
  b.set_indices(*a.connectivity, a.vertex_count);
  const bool short_indices = a.vertex_count <= 65536;
  int indices = -1;
  if (short_indices) {
    std::vector<uint16_t> idx(b.indices().begin(), b.indices().end());
    views.indices = b.view(as_bytes(idx), idx.size(), 2, true, kElementArrayBuffer, false, MeshoptFilter::kNone, true);
  } else {
    views.indices = b.view(as_bytes(b.indices()), b.indices().size(), 4, true, kElementArrayBuffer, false,
                           MeshoptFilter::kNone, true);
  }
  indices = b.accessor(views.indices, 0, short_indices ? kUnsignedShort : kUnsignedInt, "SCALAR", b.indices().size());
  add_vertex_views(a, b, &views);

  json root;
  root["asset"] = {{"version", "2.0"}, {"generator", fmt::format("meshseq {}", kVersionString)}};
  json used = json::array();
  if (a.compression != GltfCompression::kNone) used.push_back("KHR_mesh_quantization");
  if (meshopt) used.push_back("EXT_meshopt_compression");
  if (!used.empty()) {
    root["extensionsUsed"] = used;
    root["extensionsRequired"] = used;
  }
  root["meshes"] = build_meshes(a, b, views, indices);
  build_scene(a, b, &root);
  b.finish(&root, binary);

  std::string text = root.dump();
  std::vector<uint8_t> out;
  if (!binary) {
    out.assign(text.begin(), text.end());
    return out;
  }
  std::vector<uint8_t> json_chunk(text.begin(), text.end());
  pad4(&json_chunk, ' ');
  std::vector<uint8_t>& bin = b.bin();
  pad4(&bin);
  const uint64_t total = 12 + 8 + json_chunk.size() + (bin.empty() ? 0 : 8 + bin.size());
  if (total > 0xFFFFFFFFull) return LimitExceeded("glTF output of {} bytes: beyond the 4 GiB of GLB", total);
  auto put32 = [&](uint32_t x) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(x >> (8 * i)));
  };
  out.reserve(total);
  put32(0x46546C67);
  put32(2);
  put32(static_cast<uint32_t>(total));
  put32(static_cast<uint32_t>(json_chunk.size()));
  put32(0x4E4F534A);
  out.insert(out.end(), json_chunk.begin(), json_chunk.end());
  if (!bin.empty()) {
    put32(static_cast<uint32_t>(bin.size()));
    put32(0x004E4942);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

}  // namespace meshseq::io
