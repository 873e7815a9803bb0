// Research probe for issue 17 (a): motion compensation per cluster beyond
// the translation-only vectors of the paper, measured with a real encoder on
// the compensated sequence (not part of the codec).
//
//   motion_probe compensate --obj X.obj --pc2 X.pc2 --out Y.pc2 --model translation|rigid|affine --clusters N
//     k-means clusters of the vertex trajectories (displacements from frame
//     0 at 16 frames); per frame and cluster the motion from frame 0 by least
//     squares (translation, rigid by Kabsch, or affine), its parameters
//     quantized (translation 2^-16 of the diagonal, matrix entries 2^-12)
//     and range coded (second-order temporal DPCM, adaptive Exp-Golomb, one
//     model per parameter kind); writes y = x - d, d the dequantized
//     displacement of each vertex from its frame-0 position, which a decoder
//     adds back. Prints the parameter and label bits and the spreads of x and
//     y (the KG norm), so that the encoder's --kg target can be scaled.
//   motion_probe kg --pc2 X.pc2 --comp Y.pc2 --decoded Y2.pc2
//     KG error of the decoded compensated sequence with d added back,
//     relative to the original: 100 ||y - y2|| / ||x - E(x)||.
//
// The displacement uses the original frame 0 as its reference; a decoder has
// it only as decoded, so this is an optimistic bound of what compensation
// can give (docs/DECISIONS.md says how it is read).
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "meshseq/entropy/integer_coder.h"
#include "meshseq/entropy/range_coder.h"
#include "meshseq/io/formats.h"

namespace meshseq::experiments {
namespace {

struct Seq {
  uint32_t frames = 0, vertices = 0;
  std::vector<float> pos;
  Eigen::Vector3d at(uint32_t t, uint32_t v) const {
    const float* p = pos.data() + (size_t{t} * vertices + v) * 3;
    return {p[0], p[1], p[2]};
  }
};

Seq load(const std::string& pc2, const std::string& obj) {
  io::SourceOptions so;
  so.mesh_path = obj;
  auto src = io::open_source(pc2, so);
  if (!src.ok()) throw std::runtime_error(std::string(src.status().message()));
  auto s = read_all(**src);
  if (!s.ok()) throw std::runtime_error(std::string(s.status().message()));
  return {s->info.frame_count, s->info.vertex_count, std::move(s->positions)};
}

void write_pc2(const std::string& path, const Seq& s) {
  SequenceInfo info;
  info.frame_count = s.frames, info.vertex_count = s.vertices;
  io::SinkOptions so;
  so.overwrite = true;
  auto sink = io::open_sink(path, info, nullptr, so);
  if (!sink.ok()) throw std::runtime_error(std::string(sink.status().message()));
  const size_t stride = 3 * size_t{s.vertices};
  for (uint32_t t = 0; t < s.frames; ++t) {
    if (!(*sink)->write_frame(std::span<const float>(s.pos.data() + t * stride, stride)).ok()) {
      throw std::runtime_error("write");
    }
  }
  if (!(*sink)->finish().ok()) throw std::runtime_error("finish");
}

double spread(const Seq& s) {
  double sum = 0;
  for (uint32_t t = 0; t < s.frames; ++t) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (uint32_t v = 0; v < s.vertices; ++v) m += s.at(t, v);
    m /= s.vertices;
    for (uint32_t v = 0; v < s.vertices; ++v) sum += (s.at(t, v) - m).squaredNorm();
  }
  return std::sqrt(sum);
}

// k-means (k-means++ seeding, fixed seed) of the displacement trajectories.
std::vector<int> clusters_of(const Seq& s, int k) {
  std::vector<int> label(s.vertices, 0);
  if (k <= 1) return label;
  const uint32_t samples = std::min<uint32_t>(16, s.frames);
  Eigen::MatrixXd feat(s.vertices, 3 * samples);
  for (uint32_t v = 0; v < s.vertices; ++v) {
    for (uint32_t i = 0; i < samples; ++i) {
      const uint32_t t = samples == 1 ? 0 : i * (s.frames - 1) / (samples - 1);
      feat.block<1, 3>(v, 3 * i) = (s.at(t, v) - s.at(0, v)).transpose();
    }
  }
  std::mt19937 rng(1);
  Eigen::MatrixXd c(k, feat.cols());
  c.row(0) = feat.row(std::uniform_int_distribution<uint32_t>(0, s.vertices - 1)(rng));
  Eigen::VectorXd d(s.vertices);
  for (int j = 1; j < k; ++j) {
    for (uint32_t v = 0; v < s.vertices; ++v) {
      d[v] = INFINITY;
      for (int i = 0; i < j; ++i) d[v] = std::min(d[v], (feat.row(v) - c.row(i)).squaredNorm());
    }
    std::discrete_distribution<uint32_t> pick(d.data(), d.data() + d.size());
    c.row(j) = feat.row(pick(rng));
  }
  for (int it = 0; it < 30; ++it) {
    for (uint32_t v = 0; v < s.vertices; ++v) {
      double best = INFINITY;
      for (int j = 0; j < k; ++j) {
        const double e = (feat.row(v) - c.row(j)).squaredNorm();
        if (e < best) best = e, label[v] = j;
      }
    }
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(k, feat.cols());
    std::vector<int> count(k, 0);
    for (uint32_t v = 0; v < s.vertices; ++v) sum.row(label[v]) += feat.row(v), ++count[label[v]];
    for (int j = 0; j < k; ++j) {
      if (count[j]) c.row(j) = sum.row(j) / count[j];
    }
  }
  return label;
}

// Motion of points p onto x: x ~ M p + b.
void fit(const std::string& model, const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& x,
         Eigen::Matrix3d* m, Eigen::Vector3d* b) {
  Eigen::Vector3d pc = Eigen::Vector3d::Zero(), xc = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < p.size(); ++i) pc += p[i], xc += x[i];
  pc /= static_cast<double>(p.size()), xc /= static_cast<double>(p.size());
  *m = Eigen::Matrix3d::Identity();
  if (model == "affine") {
    Eigen::Matrix3d pp = Eigen::Matrix3d::Zero(), xp = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < p.size(); ++i)
      pp += (p[i] - pc) * (p[i] - pc).transpose(), xp += (x[i] - xc) * (p[i] - pc).transpose();
    *m = xp * pp.completeOrthogonalDecomposition().pseudoInverse();
  } else if (model == "rigid") {
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < p.size(); ++i) h += (p[i] - pc) * (x[i] - xc).transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
    *m = svd.matrixV() * d * svd.matrixU().transpose();
  }
  *b = xc - *m * pc;
}

// Range-coded bits of integer parameters (frames x count), second-order
// temporal DPCM, one adaptive model per parameter.
double parameter_bits(const std::vector<std::vector<int64_t>>& q) {
  if (q.empty()) return 0;
  entropy::RangeEncoder enc;
  std::vector<entropy::SIntModel> models(q[0].size());
  for (size_t t = 0; t < q.size(); ++t) {
    for (size_t i = 0; i < q[t].size(); ++i) {
      int64_t pred = 0;
      if (t >= 2) {
        pred = 2 * q[t - 1][i] - q[t - 2][i];
      } else if (t == 1) {
        pred = q[0][i];
      }
      models[i].encode(enc, static_cast<int32_t>(q[t][i] - pred));
    }
  }
  return 8.0 * static_cast<double>(enc.finish().size());
}

int compensate(const std::string& obj, const std::string& pc2, const std::string& out, const std::string& model,
               int k) {
  Seq s = load(pc2, obj);
  const std::vector<int> label = clusters_of(s, k);
  Eigen::Vector3d lo = s.at(0, 0), hi = lo;
  for (uint32_t v = 0; v < s.vertices; ++v) lo = lo.cwiseMin(s.at(0, v)), hi = hi.cwiseMax(s.at(0, v));
  const double diag = (hi - lo).norm(), step_b = diag * std::exp2(-16), step_m = std::exp2(-12);
  std::vector<std::vector<int64_t>> qb(s.frames), qm(s.frames);
  Seq y = s;
  const double spread_x = spread(s);
  for (uint32_t t = 0; t < s.frames; ++t) {
    for (int c = 0; c < k; ++c) {
      std::vector<Eigen::Vector3d> p, x;
      std::vector<uint32_t> idx;
      for (uint32_t v = 0; v < s.vertices; ++v) {
        if (label[v] == c) p.push_back(s.at(0, v)), x.push_back(s.at(t, v)), idx.push_back(v);
      }
      if (idx.empty()) continue;
      Eigen::Matrix3d m;
      Eigen::Vector3d b;
      fit(model, p, x, &m, &b);
      Eigen::Matrix3d mq = Eigen::Matrix3d::Identity();
      Eigen::Vector3d bq;
      for (int i = 0; i < 3; ++i) {
        qb[t].push_back(std::llround(b[i] / step_b));
        bq[i] = static_cast<double>(qb[t].back()) * step_b;
        for (int j = 0; j < 3 && model != "translation"; ++j) {
          qm[t].push_back(std::llround((m(i, j) - (i == j)) / step_m));
          mq(i, j) = (i == j) + static_cast<double>(qm[t].back()) * step_m;
        }
      }
      for (size_t i = 0; i < idx.size(); ++i) {
        const Eigen::Vector3d d = mq * p[i] + bq - p[i];
        float* f = y.pos.data() + (size_t{t} * s.vertices + idx[i]) * 3;
        for (int a = 0; a < 3; ++a) f[a] = static_cast<float>(s.at(t, idx[i])[a] - d[a]);
      }
    }
  }
  const double bits = parameter_bits(qb) + (model == "translation" ? 0.0 : parameter_bits(qm));
  const double label_bits = k > 1 ? s.vertices * std::log2(static_cast<double>(k)) : 0.0;
  write_pc2(out, y);
  std::printf(
      "{\"model\": \"%s\", \"clusters\": %d, \"spread_original\": %.6g, \"spread_compensated\": %.6g, "
      "\"parameter_bits\": %.0f, \"label_bits\": %.0f, \"parameter_bpvf\": %.5f}\n",
      model.c_str(), k, spread_x, spread(y), bits, label_bits,
      (bits + label_bits) / (static_cast<double>(s.frames) * s.vertices));
  return 0;
}

int kg(const std::string& pc2, const std::string& comp, const std::string& decoded) {
  const Seq x = load(pc2, ""), y = load(comp, ""), yd = load(decoded, "");
  double e = 0;
  for (size_t i = 0; i < y.pos.size(); ++i) e += (double{y.pos[i]} - yd.pos[i]) * (double{y.pos[i]} - yd.pos[i]);
  std::printf("%.4f\n", 100.0 * std::sqrt(e) / spread(x));
  return 0;
}

int run(int argc, char** argv) {
  CLI::App app{"Motion compensation per cluster (issue 17 research)"};
  std::string obj, pc2, out, model = "affine", comp, decoded;
  int clusters = 4;
  auto* c = app.add_subcommand("compensate");
  c->add_option("--obj", obj)->required();
  c->add_option("--pc2", pc2)->required();
  c->add_option("--out", out)->required();
  c->add_option("--model", model);
  c->add_option("--clusters", clusters);
  auto* k = app.add_subcommand("kg");
  k->add_option("--pc2", pc2)->required();
  k->add_option("--comp", comp)->required();
  k->add_option("--decoded", decoded)->required();
  app.require_subcommand(1);
  CLI11_PARSE(app, argc, argv);
  if (c->parsed()) return compensate(obj, pc2, out, model, clusters);
  return kg(pc2, comp, decoded);
}

}  // namespace
}  // namespace meshseq::experiments

int main(int argc, char** argv) {
  try {
    return meshseq::experiments::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "motion_probe: %s\n", e.what());
    return 1;
  }
}
