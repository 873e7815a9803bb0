#include "draco_coder.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include <chrono>
#include <cstring>

namespace meshseq::rd {
namespace {

constexpr std::string_view kMagic = "RDDR";

std::unique_ptr<draco::Mesh> make_mesh(const Connectivity& conn, std::span<const float> xyz, bool with_ids) {
  auto mesh = std::make_unique<draco::Mesh>();
  const uint32_t n = conn.vertex_count;
  mesh->set_num_points(n);
  mesh->SetNumFaces(conn.triangles.size());
  for (size_t f = 0; f < conn.triangles.size(); ++f) {
    const Triangle& t = conn.triangles[f];
    mesh->SetFace(draco::FaceIndex(static_cast<uint32_t>(f)),
                  {draco::PointIndex(t[0]), draco::PointIndex(t[1]), draco::PointIndex(t[2])});
  }
  draco::GeometryAttribute pos;
  pos.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, 3 * sizeof(float), 0);
  const int pos_id = mesh->AddAttribute(pos, true, n);
  for (uint32_t v = 0; v < n; ++v) {
    mesh->attribute(pos_id)->SetAttributeValue(draco::AttributeValueIndex(v), &xyz[3 * v]);
  }
  if (with_ids) {
    draco::GeometryAttribute id;
    id.Init(draco::GeometryAttribute::GENERIC, nullptr, 1, draco::DT_UINT32, false, sizeof(uint32_t), 0);
    const int id_id = mesh->AddAttribute(id, true, n);
    for (uint32_t v = 0; v < n; ++v) {
      mesh->attribute(id_id)->SetAttributeValue(draco::AttributeValueIndex(v), &v);
    }
  }
  return mesh;
}

draco::Encoder make_encoder(const DracoOptions& o) {
  draco::Encoder enc;
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, o.qp);
  const int speed = 10 - o.level;
  enc.SetSpeedOptions(speed, speed);
  return enc;
}

StatusOr<std::vector<uint8_t>> encode_frame(draco::Encoder& enc, const draco::Mesh& mesh, uint32_t f) {
  draco::EncoderBuffer buffer;
  const draco::Status s = enc.EncodeMeshToBuffer(mesh, &buffer);
  if (!s.ok()) return Internal("draco: frame {}: {}", f, s.error_msg_string());
  return std::vector<uint8_t>(buffer.data(), buffer.data() + buffer.size());
}

StatusOr<std::unique_ptr<draco::Mesh>> decode_frame(std::span<const uint8_t> bytes, const std::string& where) {
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  draco::Decoder dec;
  auto mesh = dec.DecodeMeshFromBuffer(&buffer);
  if (!mesh.ok()) return Corrupt("{}: draco: {}", where, mesh.status().error_msg_string());
  return std::move(mesh).value();
}

// Decoded positions, point by point.
std::vector<float> positions(const draco::Mesh& mesh) {
  const draco::PointAttribute* att = mesh.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  std::vector<float> xyz(3 * static_cast<size_t>(mesh.num_points()));
  for (uint32_t p = 0; p < mesh.num_points(); ++p) {
    att->ConvertValue<float>(att->mapped_index(draco::PointIndex(p)), 3, &xyz[3 * p]);
  }
  return xyz;
}

}  // namespace

StatusOr<EncodeReport> draco_encode(const Sequence& s, const DracoOptions& o, std::vector<uint8_t>* file) {
  if (o.qp < 1 || o.qp > 30 || o.level < 0 || o.level > 10) return InvalidArgument("draco: bad qp or level");
  const auto t0 = std::chrono::steady_clock::now();
  EncodeReport report;
  report.coder = "draco";
  report.params = fmt::format("qp={} level={}", o.qp, o.level);
  report.connectivity_method = "draco-edgebreaker";
  ByteWriter w;
  write_magic(w, kMagic);
  w.write_le<uint32_t>(s.info.frame_count);
  w.write_le<uint32_t>(s.info.vertex_count);
  draco::Encoder enc = make_encoder(o);
  for (uint32_t f = 0; f < s.info.frame_count; ++f) {
    std::unique_ptr<draco::Mesh> mesh = make_mesh(s.connectivity, s.frame(f), false);
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, encode_frame(enc, *mesh, f));
    write_block(w, bytes);
  }
  report.bytes = w.size();
  *file = std::move(w.bytes());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

StatusOr<Correspondence> draco_correspondence(const Sequence& s, const DracoOptions& o) {
  draco::Encoder enc = make_encoder(o);
  Correspondence out;
  for (uint32_t f = 0; f < s.info.frame_count; ++f) {
    const std::string where = fmt::format("draco: frame {}", f);
    std::unique_ptr<draco::Mesh> plain = make_mesh(s.connectivity, s.frame(f), false);
    std::unique_ptr<draco::Mesh> tagged = make_mesh(s.connectivity, s.frame(f), true);
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> b1, encode_frame(enc, *plain, f));
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> b2, encode_frame(enc, *tagged, f));
    MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<draco::Mesh> m1, decode_frame(b1, where));
    MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<draco::Mesh> m2, decode_frame(b2, where));
    // The extra attribute changes Draco's point numbering but not its
    // traversal: decoded face i of both passes is the same triangle, corner
    // by corner. That maps pass-1 points to pass-2 points exactly; the map
    // is checked to be consistent, complete and to carry bit-identical
    // positions before the ids are trusted.
    if (m1->num_points() != m2->num_points() || m1->num_faces() != m2->num_faces()) {
      return Internal("{}: the id pass decoded {} points / {} faces, the counted pass {} / {}", where, m2->num_points(),
                      m2->num_faces(), m1->num_points(), m1->num_faces());
    }
    const uint32_t points = m1->num_points();
    constexpr uint32_t kUnset = 0xFFFFFFFFu;
    std::vector<uint32_t> to_pass2(points, kUnset);
    for (draco::FaceIndex fi(0); fi < m1->num_faces(); ++fi) {
      for (int c = 0; c < 3; ++c) {
        const uint32_t x = m1->face(fi)[c].value(), y = m2->face(fi)[c].value();
        if (to_pass2[x] == kUnset) to_pass2[x] = y;
        if (to_pass2[x] != y) return Internal("{}: the passes' faces disagree at face {}", where, fi.value());
      }
    }
    const std::vector<float> p1 = positions(*m1), p2 = positions(*m2);
    const draco::PointAttribute* ids = m2->GetNamedAttribute(draco::GeometryAttribute::GENERIC);
    if (ids == nullptr) return Internal("{}: the id attribute is missing after decoding", where);
    std::vector<uint32_t> map(points);
    for (uint32_t p = 0; p < points; ++p) {
      const uint32_t q = to_pass2[p];
      if (q == kUnset) return Internal("{}: point {} is in no face", where, p);
      if (std::memcmp(&p1[3 * p], &p2[3 * static_cast<size_t>(q)], 3 * sizeof(float)) != 0) {
        return Internal("{}: point {} has other positions in the id pass", where, p);
      }
      ids->ConvertValue<uint32_t>(ids->mapped_index(draco::PointIndex(q)), 1, &map[p]);
      if (map[p] >= s.info.vertex_count) return Internal("{}: decoded id {} out of range", where, map[p]);
    }
    out.frames.push_back(std::move(map));
  }
  return out;
}

StatusOr<Sequence> draco_decode(std::span<const uint8_t> file, const Correspondence& ids, const std::string& name) {
  ByteReader r(file);
  MESHSEQ_RETURN_IF_ERROR(read_magic(r, kMagic, name));
  uint32_t frames = 0, n = 0;
  if (!r.read_le(&frames) || !r.read_le(&n)) return Truncated("{}: truncated header", name);
  if (frames == 0 || n == 0 || frames > r.remaining()) return Corrupt("{}: bad header", name);
  if (ids.frames.size() != frames)
    return InvalidArgument("{}: the correspondence has {} frames", name, ids.frames.size());
  Sequence out;
  out.info.frame_count = frames;
  out.info.vertex_count = n;
  out.positions.assign(static_cast<size_t>(frames) * 3 * n, 0.0f);
  std::vector<uint8_t> filled(n);
  for (uint32_t f = 0; f < frames; ++f) {
    const std::string where = fmt::format("{}: frame {}", name, f);
    std::span<const uint8_t> block;
    MESHSEQ_RETURN_IF_ERROR(read_block(r, &block, where));
    MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<draco::Mesh> mesh, decode_frame(block, where));
    const std::vector<uint32_t>& map = ids.frames[f];
    if (map.size() != mesh->num_points()) return InvalidArgument("{}: correspondence size mismatch", where);
    const std::vector<float> xyz = positions(*mesh);
    std::span<float> dst = out.frame(f);
    std::fill(filled.begin(), filled.end(), 0);
    for (uint32_t p = 0; p < map.size(); ++p) {
      std::memcpy(&dst[3 * static_cast<size_t>(map[p])], &xyz[3 * p], 3 * sizeof(float));
      filled[map[p]] = 1;
    }
    if (std::find(filled.begin(), filled.end(), 0) != filled.end()) {
      return Corrupt("{}: some input vertices have no decoded point", where);
    }
    if (f == 0) {
      out.connectivity.vertex_count = n;
      for (draco::FaceIndex fi(0); fi < mesh->num_faces(); ++fi) {
        const draco::Mesh::Face& face = mesh->face(fi);
        out.connectivity.triangles.push_back({map[face[0].value()], map[face[1].value()], map[face[2].value()]});
      }
    }
  }
  if (!r.at_end()) return Corrupt("{}: {} unexpected bytes at the end", name, r.remaining());
  return out;
}

}  // namespace meshseq::rd
