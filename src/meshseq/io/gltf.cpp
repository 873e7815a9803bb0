// glTF 2.0 morph-target animation (.gltf with data-URI or external buffers,
// .glb), through tinygltf (loading: gltf_document.cpp).
//
// Read: what a viewer shows, frame by frame. The mesh nodes of the scene
// (their meshes' first primitive: TRIANGLES, POSITION and indices, morph
// targets of POSITION deltas) with the same faces as the first one are the
// candidates; at each frame's time the first animation that drives them
// gives their weights (STEP, LINEAR or CUBICSPLINE, evaluated as the spec
// says) and their nodes' transforms; the one node shown (with several: the
// one whose world transform is not degenerate, meshseq's way of switching
// between frame ranges) gives positions = world * (base + sum_j w_j delta_j),
// the sum in float32 in target order skipping zero weights (so a one-hot
// frame is exactly base + delta_k), the transform in double and left out
// when it is the identity. Frames: the grid the writer records in the
// animation's extras (meshseq.frames at meshseq.frameRate), else one frame
// per key time of the weights channels. KHR_mesh_quantization accessors and
// EXT_meshopt_compression views are read. Without an animation the file is
// one frame with the default weights. The whole file is in memory; frames
// are evaluated one at a time from the accessors.
//
// Write (exact, `convert`): one morph target per frame (frame 0 included), a
// STEP weights animation with weight 1 on target k at time k / fps (25 fps
// when the rate is unknown), default mesh weights selecting target 0, and
// the base chosen by make_exact_morph_targets() so that float(base +
// delta_k) is frame k bit for bit. The output is built in memory and written
// at finish(). The compressed basis writer is gltf_morph_writer.cpp.
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <set>
#include <sstream>

#include "meshseq/core/file.h"
#include "meshseq/io/gltf_exact.h"
#include "meshseq/io/gltf_internal.h"
#include "meshseq/io/gltf_morph.h"
#include "meshseq/io/io_internal.h"
#include "meshseq/version.h"

namespace meshseq::io::internal {

namespace {

// tinygltf takes lengths as unsigned int, and GLB stores a uint32 length.
constexpr uint64_t kMaxFileBytes = 0xFFFFFFFFull;
// Node hierarchies deeper than this are refused (a cycle would never end).
constexpr size_t kMaxNodeDepth = 64;
// The frame grid of the extras: at most this many frames per key of the
// animation (a tiny file must not claim endless frames), and 2^24 in all.
constexpr uint64_t kMaxFramesPerKey = 1024;
constexpr uint64_t kMaxGridFrames = uint64_t{1} << 24;

constexpr const char* kSupportedExtensions[] = {"KHR_mesh_quantization", "EXT_meshopt_compression"};

// ---------------------------------------------------------------------------
// Reader.

// One mesh's first primitive, read once.
struct MeshData {
  int mesh = -1;
  std::vector<float> base;  // 3V, local units
  std::vector<AccessorView> targets;
  std::vector<Triangle> triangles;
  std::vector<float> default_weights;  // mesh.weights, or zeros
};

// A node showing a mesh, with its ancestors (root first) and its animation.
struct Drawable {
  int node = -1;  // -1: mesh 0 without a node (files with no nodes)
  size_t mesh = 0;
  std::vector<int> chain;
  std::optional<Track> weights;
  std::vector<float> static_weights;
};

// A node's animated translation, rotation and scale.
struct NodeTracks {
  std::optional<Track> translation, rotation, scale;
};

class GltfSource final : public FormatSource {
 public:
  explicit GltfSource(GltfDocument doc) : doc_(std::move(doc)), path_(doc_.path), m_(doc_.model) {}

  Status load(const SourceOptions& options) {
    for (const std::string& e : m_.extensionsRequired) {
      if (std::find(std::begin(kSupportedExtensions), std::end(kSupportedExtensions), e) ==
          std::end(kSupportedExtensions)) {
        std::string list;
        for (const auto& r : m_.extensionsRequired) list += (list.empty() ? "" : ", ") + r;
        return Unsupported("{}: requires the glTF extension(s) {}, not supported", path_, list);
      }
    }
    if (m_.meshes.empty()) return Corrupt("{}: no mesh", path_);
    const GltfChecker check(doc_);
    MESHSEQ_RETURN_IF_ERROR(find_drawables(check, options));
    MESHSEQ_RETURN_IF_ERROR(load_animation(check));
    const MeshData& first = meshes_[drawables_[0].mesh];
    info_.vertex_count = static_cast<uint32_t>(first.base.size() / 3);
    connectivity_.vertex_count = info_.vertex_count;
    connectivity_.triangles = first.triangles;
    delta_.resize(first.base.size());
    return {};
  }

  const SequenceInfo& info() const override { return info_; }
  const Connectivity* connectivity() const override { return &connectivity_; }
  std::string frame_location(uint32_t index) const override { return fmt::format("{}: frame {}", path_, index); }
  uint64_t input_bytes() const override { return doc_.file_bytes; }

  Status read_frame(uint32_t index, std::span<float> xyz) override {
    const float t = times_.empty() ? 0.0f : times_[index];
    size_t shown = 0;
    Matrix4 world = identity_matrix();
    if (drawables_.size() > 1) {
      size_t visible = 0;
      for (size_t d = 0; d < drawables_.size(); ++d) {
        const Matrix4 w = world_matrix(drawables_[d], t);
        if (!shows(w)) continue;
        if (visible++ == 0) {
          shown = d;
          world = w;
        } else {
          return Corrupt("{}: nodes {} and {} are both shown (meshseq reads one surface per frame)",
                         frame_location(index), drawables_[shown].node, drawables_[d].node);
        }
      }
      if (visible == 0) return Corrupt("{}: no mesh node is shown", frame_location(index));
    } else {
      world = world_matrix(drawables_[0], t);
    }
    const Drawable& d = drawables_[shown];
    const MeshData& mesh = meshes_[d.mesh];
    std::copy(mesh.base.begin(), mesh.base.end(), xyz.begin());
    const size_t k = mesh.targets.size();
    weights_row_.resize(k);
    if (d.weights) {
      d.weights->sample(t, weights_row_.data());
    } else {
      std::copy(d.static_weights.begin(), d.static_weights.end(), weights_row_.begin());
    }
    for (size_t j = 0; j < k; ++j) {
      const float w = weights_row_[j];
      if (!std::isfinite(w)) {
        return Corrupt("{}: weight of morph target {} is not finite", frame_location(index), j);
      }
      // Skipping zero weights keeps a one-hot frame exact: base + 1 * delta.
      if (w == 0.0f || mesh.targets[j].empty()) continue;
      mesh.targets[j].read_floats(0, info_.vertex_count, delta_.data());
      for (size_t i = 0; i < xyz.size(); ++i) xyz[i] = xyz[i] + w * delta_[i];
    }
    if (!is_identity(world)) {
      for (size_t i = 0; i < xyz.size(); i += 3) {
        const double x = xyz[i], y = xyz[i + 1], z = xyz[i + 2];
        for (int c = 0; c < 3; ++c) {
          xyz[i + c] = static_cast<float>(world[c] * x + world[4 + c] * y + world[8 + c] * z + world[12 + c]);
        }
      }
    }
    return {};
  }

 private:
  // The mesh nodes of the default scene (every root node without scenes),
  // depth first; without nodes, mesh 0 alone.
  Status find_drawables(const GltfChecker& check, const SourceOptions& options) {
    std::vector<int> roots;
    if (!m_.scenes.empty()) {
      const int s = m_.defaultScene >= 0 && size_t(m_.defaultScene) < m_.scenes.size() ? m_.defaultScene : 0;
      roots = m_.scenes[size_t(s)].nodes;
    } else {
      std::vector<char> child(m_.nodes.size(), 0);
      for (const auto& n : m_.nodes) {
        for (int c : n.children) {
          if (c >= 0 && size_t(c) < child.size()) child[size_t(c)] = 1;
        }
      }
      for (size_t i = 0; i < m_.nodes.size(); ++i) {
        if (!child[i]) roots.push_back(static_cast<int>(i));
      }
    }
    std::vector<std::pair<int, std::vector<int>>> found;  // node, chain
    std::vector<int> chain;
    std::set<int> on_path;
    std::function<Status(int)> visit = [&](int n) -> Status {
      if (n < 0 || size_t(n) >= m_.nodes.size()) return Corrupt("{}: node {} does not exist", path_, n);
      if (on_path.count(n) || chain.size() >= kMaxNodeDepth) {
        return Corrupt("{}: the node hierarchy loops or is deeper than {} at node {}", path_, kMaxNodeDepth, n);
      }
      chain.push_back(n);
      on_path.insert(n);
      if (m_.nodes[size_t(n)].mesh >= 0) found.emplace_back(n, chain);
      for (int c : m_.nodes[size_t(n)].children) MESHSEQ_RETURN_IF_ERROR(visit(c));
      chain.pop_back();
      on_path.erase(n);
      return {};
    };
    for (int r : roots) MESHSEQ_RETURN_IF_ERROR(visit(r));
    if (found.empty()) found.emplace_back(-1, std::vector<int>{});
    size_t ignored = 0;
    for (auto& [node, node_chain] : found) {
      const int mesh = node < 0 ? 0 : m_.nodes[size_t(node)].mesh;
      if (size_t(mesh) >= m_.meshes.size())
        return Corrupt("{}: node {} uses mesh {}, which does not exist", path_, node, mesh);
      size_t at = 0;
      while (at < meshes_.size() && meshes_[at].mesh != mesh) ++at;
      if (at == meshes_.size()) {
        MeshData data;
        MESHSEQ_RETURN_IF_ERROR(load_mesh(check, mesh, &data));
        if (!meshes_.empty() &&
            (data.base.size() != meshes_[0].base.size() || data.triangles != meshes_[0].triangles)) {
          ++ignored;  // another surface: not part of this sequence
          continue;
        }
        meshes_.push_back(std::move(data));
      }
      Drawable d;
      d.node = node;
      d.mesh = at;
      d.chain = node_chain;
      d.static_weights = meshes_[at].default_weights;
      if (node >= 0 && !m_.nodes[size_t(node)].weights.empty()) {
        const auto& w = m_.nodes[size_t(node)].weights;
        if (w.size() != d.static_weights.size()) {
          return Corrupt("{}: node {} has {} weights for {} morph targets", path_, node, w.size(),
                         d.static_weights.size());
        }
        for (size_t j = 0; j < w.size(); ++j) d.static_weights[j] = static_cast<float>(w[j]);
      }
      drawables_.push_back(std::move(d));
    }
    const tinygltf::Mesh& mesh0 = m_.meshes[size_t(meshes_[0].mesh)];
    if (ignored > 0 || mesh0.primitives.size() > 1 || m_.meshes.size() > meshes_.size()) {
      emit_note(options, fmt::format("{}: reading primitive 0 of mesh {} ({} meshes, {} primitives in it, {} other "
                                     "surfaces ignored)",
                                     path_, meshes_[0].mesh, m_.meshes.size(), mesh0.primitives.size(), ignored));
    }
    return {};
  }

  Status load_mesh(const GltfChecker& check, int index, MeshData* out) {
    const tinygltf::Mesh& mesh = m_.meshes[size_t(index)];
    out->mesh = index;
    if (mesh.primitives.empty()) return Corrupt("{}: mesh {} has no primitive", path_, index);
    const tinygltf::Primitive& prim = mesh.primitives[0];
    if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES) {
      return Unsupported("{}: mesh {} primitive 0 has mode {} (only TRIANGLES, 4, is read)", path_, index, prim.mode);
    }
    auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) return Corrupt("{}: mesh {} primitive 0 has no POSITION", path_, index);
    MESHSEQ_ASSIGN_OR_RETURN(AccessorView positions,
                             check.accessor(pos->second, TINYGLTF_TYPE_VEC3,
                                            {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_BYTE,
                                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_SHORT,
                                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT},
                                            "POSITION"));
    if (positions.count > UINT32_MAX) return LimitExceeded("{}: more than 2^32 vertices", path_);
    const uint32_t v = static_cast<uint32_t>(positions.count);
    out->base.resize(size_t{v} * 3);
    positions.read_floats(0, v, out->base.data());
    MESHSEQ_RETURN_IF_ERROR(load_triangles(check, prim, v, &out->triangles));
    for (size_t j = 0; j < prim.targets.size(); ++j) {
      auto t = prim.targets[j].find("POSITION");
      if (t == prim.targets[j].end()) {
        out->targets.emplace_back();  // no POSITION: a zero delta
        continue;
      }
      MESHSEQ_ASSIGN_OR_RETURN(
          AccessorView delta,
          check.accessor(t->second, TINYGLTF_TYPE_VEC3,
                         {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_BYTE, TINYGLTF_COMPONENT_TYPE_SHORT},
                         fmt::format("morph target {} POSITION", j)));
      if (delta.count != v) {
        return Corrupt("{}: morph target {} has {} positions for {} vertices", path_, j, delta.count, v);
      }
      out->targets.push_back(delta);
    }
    out->default_weights.assign(out->targets.size(), 0.0f);
    if (!mesh.weights.empty()) {
      if (mesh.weights.size() != out->targets.size()) {
        return Corrupt("{}: mesh {} has {} default weights for {} morph targets", path_, index, mesh.weights.size(),
                       out->targets.size());
      }
      for (size_t j = 0; j < mesh.weights.size(); ++j) out->default_weights[j] = static_cast<float>(mesh.weights[j]);
    }
    return {};
  }

  Status load_triangles(const GltfChecker& check, const tinygltf::Primitive& prim, uint32_t v,
                        std::vector<Triangle>* triangles) {
    if (prim.indices < 0) {
      if (v % 3 != 0) {
        return Corrupt("{}: {} vertices without indices do not make triangles", path_, v);
      }
      for (uint32_t i = 0; i < v; i += 3) triangles->push_back({i, i + 1, i + 2});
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
    triangles->resize(indices.count / 3);
    for (size_t i = 0; i < indices.count; ++i) {
      const uint32_t index = indices.read_index(i);
      if (index >= v) {
        return Corrupt("{}: index {} (triangle {}) is {}, beyond the {} vertices", path_, i, i / 3 + 1, index, v);
      }
      (*triangles)[i / 3][i % 3] = index;
    }
    return {};
  }

  // The first animation with a channel that moves a drawable: its weights
  // channels and the transform channels of the drawables' chains. Then the
  // frames: the writer's grid, or the weights channels' key times.
  Status load_animation(const GltfChecker& check) {
    std::set<int> chain_nodes;
    for (const Drawable& d : drawables_) chain_nodes.insert(d.chain.begin(), d.chain.end());
    auto drawable_of = [&](int node) -> Drawable* {
      for (Drawable& d : drawables_) {
        if (d.node == node && node >= 0) return &d;
      }
      return nullptr;
    };
    const tinygltf::Animation* animation = nullptr;
    size_t animation_index = 0;
    for (size_t a = 0; a < m_.animations.size() && !animation; ++a) {
      for (const auto& c : m_.animations[a].channels) {
        const bool weights = c.target_path == "weights" && drawable_of(c.target_node) &&
                             !meshes_[drawable_of(c.target_node)->mesh].targets.empty();
        const bool moves =
            (c.target_path == "translation" || c.target_path == "rotation" || c.target_path == "scale") &&
            chain_nodes.count(c.target_node);
        if (weights || moves) {
          animation = &m_.animations[a];
          animation_index = a;
          break;
        }
      }
    }
    if (!animation) {
      info_.frame_count = 1;
      return {};
    }
    uint64_t keys = 0;
    for (size_t ci = 0; ci < animation->channels.size(); ++ci) {
      const tinygltf::AnimationChannel& c = animation->channels[ci];
      const std::string what = fmt::format("{}: animation {} channel {}", path_, animation_index, ci);
      if (c.target_path == "weights") {
        Drawable* d = drawable_of(c.target_node);
        if (!d || d->weights || meshes_[d->mesh].targets.empty()) continue;
        MESHSEQ_ASSIGN_OR_RETURN(Track t, load_track(check, *animation, c.sampler, TINYGLTF_TYPE_SCALAR,
                                                     meshes_[d->mesh].targets.size(), what));
        keys += t.times.size();
        d->weights = std::move(t);
        continue;
      }
      if (!chain_nodes.count(c.target_node)) continue;
      NodeTracks& n = node_tracks_[c.target_node];
      std::optional<Track>* slot = c.target_path == "translation" ? &n.translation
                                   : c.target_path == "rotation"  ? &n.rotation
                                   : c.target_path == "scale"     ? &n.scale
                                                                  : nullptr;
      if (!slot || *slot) continue;
      const bool rotation = c.target_path == "rotation";
      MESHSEQ_ASSIGN_OR_RETURN(
          Track t, load_track(check, *animation, c.sampler, rotation ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3,
                              rotation ? 4 : 3, what));
      t.quaternion = rotation;
      keys += t.times.size();
      *slot = std::move(t);
    }
    return load_frames(*animation, animation_index, keys);
  }

  Status load_frames(const tinygltf::Animation& animation, size_t index, uint64_t keys) {
    // tinygltf's Value::Get asserts that it is called on an object.
    if (animation.extras.Has("meshseq") && animation.extras.Get("meshseq").IsObject()) {
      const tinygltf::Value& grid = animation.extras.Get("meshseq");
      const tinygltf::Value null_value;
      const tinygltf::Value& frames = grid.Has("frames") ? grid.Get("frames") : null_value;
      const tinygltf::Value& rate = grid.Has("frameRate") ? grid.Get("frameRate") : null_value;
      const double f = frames.IsNumber() ? frames.GetNumberAsDouble() : -1.0;
      const double fps = rate.IsNumber() ? rate.GetNumberAsDouble() : -1.0;
      if (!(f >= 1.0) || f != std::floor(f) || !(fps > 0.0) || !std::isfinite(fps)) {
        return Corrupt("{}: animation {}: extras.meshseq needs frames >= 1 and frameRate > 0", path_, index);
      }
      if (f > static_cast<double>(std::min(kMaxGridFrames, kMaxFramesPerKey * std::max<uint64_t>(keys, 1)))) {
        return LimitExceeded("{}: animation {}: extras.meshseq claims {} frames for {} keys", path_, index, f, keys);
      }
      info_.frame_count = static_cast<uint32_t>(f);
      info_.frame_rate = fps;
      info_.start_time = 0.0;
      times_.resize(info_.frame_count);
      for (uint32_t k = 0; k < info_.frame_count; ++k) {
        times_[k] = static_cast<float>(static_cast<double>(k) / fps);
      }
      return {};
    }
    std::set<float> union_times;
    for (const Drawable& d : drawables_) {
      if (d.weights) union_times.insert(d.weights->times.begin(), d.weights->times.end());
    }
    if (union_times.empty()) {
      info_.frame_count = 1;
      return {};
    }
    if (union_times.size() > UINT32_MAX) return LimitExceeded("{}: more than 2^32 key times", path_);
    times_.assign(union_times.begin(), union_times.end());
    info_.frame_count = static_cast<uint32_t>(times_.size());
    info_.frame_rate = frame_rate_from_times(times_);
    info_.start_time = times_[0];
    return {};
  }

  // The node's local matrix at time t: its matrix, or its translation,
  // rotation and scale with the animated ones sampled.
  Matrix4 local_matrix(int node, float t) const {
    const tinygltf::Node& n = m_.nodes[size_t(node)];
    const auto tracks = node_tracks_.find(node);
    const bool animated = tracks != node_tracks_.end();
    if (n.matrix.size() == 16 && !animated) {
      Matrix4 m;
      std::copy(n.matrix.begin(), n.matrix.end(), m.begin());
      return m;
    }
    std::array<double, 3> tr{0, 0, 0}, sc{1, 1, 1};
    std::array<double, 4> ro{0, 0, 0, 1};
    if (n.translation.size() == 3) std::copy(n.translation.begin(), n.translation.end(), tr.begin());
    if (n.rotation.size() == 4) std::copy(n.rotation.begin(), n.rotation.end(), ro.begin());
    if (n.scale.size() == 3) std::copy(n.scale.begin(), n.scale.end(), sc.begin());
    if (animated) {
      float v[4];
      const NodeTracks& nt = tracks->second;
      if (nt.translation) {
        nt.translation->sample(t, v);
        tr = {v[0], v[1], v[2]};
      }
      if (nt.rotation) {
        nt.rotation->sample(t, v);
        ro = {v[0], v[1], v[2], v[3]};
      }
      if (nt.scale) {
        nt.scale->sample(t, v);
        sc = {v[0], v[1], v[2]};
      }
    }
    if (tr == std::array<double, 3>{0, 0, 0} && sc == std::array<double, 3>{1, 1, 1} &&
        ro == std::array<double, 4>{0, 0, 0, 1}) {
      return identity_matrix();
    }
    return trs_matrix(tr, ro, sc);
  }

  Matrix4 world_matrix(const Drawable& d, float t) const {
    Matrix4 m = identity_matrix();
    for (int node : d.chain) {
      const Matrix4 local = local_matrix(node, t);
      if (!is_identity(local)) m = is_identity(m) ? local : multiply(m, local);
    }
    return m;
  }

  // Shown: a finite transform that does not collapse the mesh.
  static bool shows(const Matrix4& m) {
    const double det =
        m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) + m[8] * (m[1] * m[6] - m[5] * m[2]);
    return std::isfinite(det) && det != 0.0;
  }

  GltfDocument doc_;
  const std::string& path_;
  const tinygltf::Model& m_;
  SequenceInfo info_;
  Connectivity connectivity_;
  std::vector<MeshData> meshes_;
  std::vector<Drawable> drawables_;
  std::map<int, NodeTracks> node_tracks_;
  std::vector<float> times_;  // per frame (empty: one frame at time 0)
  std::vector<float> weights_row_;
  std::vector<float> delta_;
};

StatusOr<std::unique_ptr<FormatSource>> open_document(const std::string& path, bool binary, std::vector<uint8_t> bytes,
                                                      const SourceOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(GltfDocument doc, load_gltf_document(path, binary, std::move(bytes)));
  auto source = std::make_unique<GltfSource>(std::move(doc));
  MESHSEQ_RETURN_IF_ERROR(source->load(options));
  return std::unique_ptr<FormatSource>(std::move(source));
}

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
  return open_document(path, binary, std::move(bytes), options);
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

namespace meshseq::io {

StatusOr<std::unique_ptr<FrameSource>> open_gltf_bytes(std::vector<uint8_t> bytes, bool binary,
                                                       const std::string& name) {
  return no_throw(name, [&]() -> StatusOr<std::unique_ptr<FrameSource>> {
    MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<internal::FormatSource> inner,
                             internal::open_document(name, binary, std::move(bytes), SourceOptions{}));
    return internal::make_checked_source(std::move(inner), name);
  });
}

}  // namespace meshseq::io
