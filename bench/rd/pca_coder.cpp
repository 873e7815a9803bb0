#include "pca_coder.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "meshseq/entropy/integer_coder.h"
#include "meshseq/entropy/range_coder.h"

namespace meshseq::rd {
namespace {

constexpr std::string_view kMagic = "RDPC";

double bbox_diagonal(std::span<const float> xyz) {
  double lo[3], hi[3];
  for (int c = 0; c < 3; ++c) lo[c] = hi[c] = xyz[c];
  for (size_t i = 0; i < xyz.size(); ++i) {
    lo[i % 3] = std::min<double>(lo[i % 3], xyz[i]);
    hi[i % 3] = std::max<double>(hi[i % 3], xyz[i]);
  }
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                   (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

int32_t quantize(double x, double step) {
  const double k = std::round(x / step);
  return static_cast<int32_t>(std::clamp(k, -2147483647.0, 2147483647.0));
}

// A stream of integers with one adaptive model; `differential` codes each
// value as the difference from the previous one of the same stride lane.
std::vector<uint8_t> encode_ints(std::span<const int32_t> v, int stride, bool differential) {
  entropy::RangeEncoder enc;
  std::vector<entropy::SIntModel> models(stride);
  for (size_t i = 0; i < v.size(); ++i) {
    const int64_t prev = differential && i >= static_cast<size_t>(stride) ? v[i - stride] : 0;
    models[i % stride].encode(enc, static_cast<int32_t>(v[i] - prev));
  }
  return enc.finish();
}

Status decode_ints(std::span<const uint8_t> bytes, int stride, bool differential, std::span<int32_t> out,
                   const std::string& where) {
  entropy::RangeDecoder dec(bytes);
  std::vector<entropy::SIntModel> models(stride);
  for (size_t i = 0; i < out.size(); ++i) {
    int32_t d = 0;
    if (!models[i % stride].decode(dec, &d)) return Corrupt("{}: bad value", where);
    const int64_t prev = differential && i >= static_cast<size_t>(stride) ? out[i - stride] : 0;
    out[i] = static_cast<int32_t>(prev + d);
  }
  if (!dec.finished_exactly()) return Corrupt("{}: stream not consumed exactly", where);
  return Status();
}

}  // namespace

StatusOr<EncodeReport> pca_encode(const Sequence& s, const PcaOptions& o, std::vector<uint8_t>* file) {
  if (o.components < 1) return InvalidArgument("pca: components must be >= 1");
  if (o.bits < 1 || o.bits > 30) return InvalidArgument("pca: bits must be 1..30");
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index rows = 3 * static_cast<Eigen::Index>(s.info.vertex_count);
  const Eigen::Index frames = s.info.frame_count;
  // Trajectory matrix, mean shape removed.
  Eigen::MatrixXd a(rows, frames);
  for (Eigen::Index t = 0; t < frames; ++t) {
    std::span<const float> f = s.frame(static_cast<uint32_t>(t));
    for (Eigen::Index i = 0; i < rows; ++i) a(i, t) = f[i];
  }
  const Eigen::VectorXd mean = a.rowwise().mean();
  a.colwise() -= mean;
  // Leading singular pairs through the smaller Gram matrix.
  Eigen::MatrixXd u, c;  // rows x k basis, k x frames coefficients
  Eigen::VectorXd sv;
  if (rows >= frames) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a.transpose() * a);
    const Eigen::VectorXd lambda = eig.eigenvalues().reverse();
    const Eigen::MatrixXd v = eig.eigenvectors().rowwise().reverse();
    sv = lambda.cwiseMax(0.0).cwiseSqrt();
    u = a * v;
    for (Eigen::Index j = 0; j < u.cols(); ++j) u.col(j) /= std::max(sv(j), 1e-300);
    c = sv.asDiagonal() * v.transpose();
  } else {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a * a.transpose());
    sv = eig.eigenvalues().reverse().cwiseMax(0.0).cwiseSqrt();
    u = eig.eigenvectors().rowwise().reverse();
    c = u.transpose() * a;
  }
  // Components beyond the numerical rank carry nothing.
  Eigen::Index k = std::min<Eigen::Index>(o.components, sv.size());
  while (k > 1 && sv(k - 1) <= 1e-9 * sv(0)) --k;

  const double delta = bbox_diagonal(s.frame(0)) * std::ldexp(1.0, -o.bits);
  EncodeReport report;
  report.coder = "pca";
  report.params = fmt::format("k={} bits={}", k, o.bits);
  ByteWriter w;
  write_magic(w, kMagic);
  w.write_le<uint32_t>(s.info.frame_count);
  w.write_le<uint32_t>(s.info.vertex_count);
  w.write_le<uint16_t>(static_cast<uint16_t>(k));
  w.write_le<float>(static_cast<float>(delta));
  std::vector<float> sj(k);
  for (Eigen::Index j = 0; j < k; ++j) {
    sj[j] = static_cast<float>(sv(j));
    w.write_le<float>(sj[j]);
  }
  connectivity::Method used;
  MESHSEQ_ASSIGN_OR_RETURN(connectivity::Encoded conn,
                           encode_connectivity(s.connectivity, o.connectivity, true, &used));
  report.connectivity_method = connectivity_method_name(used);
  report.connectivity_bytes = conn.bytes.size();
  write_block(w, conn.bytes);
  // The steps the decoder derives from the float32 header values.
  const double fdelta = static_cast<float>(delta);
  const double mean_step = fdelta / std::sqrt(static_cast<double>(frames));
  std::vector<int32_t> q(rows);
  for (Eigen::Index i = 0; i < rows; ++i) q[i] = quantize(mean(i), mean_step);
  write_block(w, encode_ints(q, 3, true));
  for (Eigen::Index j = 0; j < k; ++j) {
    const double step = sj[j] > 0 ? fdelta / sj[j] : 1.0;
    for (Eigen::Index i = 0; i < rows; ++i) q[i] = quantize(u(i, j), step);
    write_block(w, encode_ints(q, 3, false));
  }
  std::vector<int32_t> qc(frames);
  for (Eigen::Index j = 0; j < k; ++j) {
    for (Eigen::Index t = 0; t < frames; ++t) qc[t] = quantize(c(j, t), fdelta);
    write_block(w, encode_ints(qc, 1, true));
  }
  report.bytes = w.size();
  *file = std::move(w.bytes());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

StatusOr<Sequence> pca_decode(std::span<const uint8_t> file, const std::string& name) {
  ByteReader r(file);
  MESHSEQ_RETURN_IF_ERROR(read_magic(r, kMagic, name));
  uint32_t frames = 0, n = 0;
  uint16_t k = 0;
  float fdelta = 0;
  if (!r.read_le(&frames) || !r.read_le(&n) || !r.read_le(&k) || !r.read_le(&fdelta)) {
    return Truncated("{}: truncated header", name);
  }
  if (frames == 0 || n == 0 || k == 0 || !(fdelta > 0) || n > (1u << 26) || frames > (1u << 20)) {
    return Corrupt("{}: bad header", name);
  }
  std::vector<float> sj(k);
  for (float& x : sj) {
    if (!r.read_le(&x)) return Truncated("{}: truncated header", name);
  }
  std::span<const uint8_t> block;
  MESHSEQ_RETURN_IF_ERROR(read_block(r, &block, name));
  MESHSEQ_ASSIGN_OR_RETURN(connectivity::Decoded conn, connectivity::decode(block, n));
  const size_t rows = 3 * static_cast<size_t>(n);
  const double delta = fdelta;
  const double mean_step = delta / std::sqrt(static_cast<double>(frames));
  std::vector<int32_t> q(rows);
  MESHSEQ_RETURN_IF_ERROR(read_block(r, &block, name));
  MESHSEQ_RETURN_IF_ERROR(decode_ints(block, 3, true, q, name + ": mean"));
  std::vector<double> mean(rows);
  for (size_t i = 0; i < rows; ++i) mean[i] = q[i] * mean_step;
  std::vector<double> u(rows * k);  // column j at u[j * rows]
  for (uint16_t j = 0; j < k; ++j) {
    MESHSEQ_RETURN_IF_ERROR(read_block(r, &block, name));
    MESHSEQ_RETURN_IF_ERROR(decode_ints(block, 3, false, q, fmt::format("{}: basis {}", name, j)));
    const double step = sj[j] > 0 ? delta / sj[j] : 1.0;
    for (size_t i = 0; i < rows; ++i) u[j * rows + i] = q[i] * step;
  }
  std::vector<int32_t> qc(frames);
  std::vector<double> c(static_cast<size_t>(k) * frames);
  for (uint16_t j = 0; j < k; ++j) {
    MESHSEQ_RETURN_IF_ERROR(read_block(r, &block, name));
    MESHSEQ_RETURN_IF_ERROR(decode_ints(block, 1, true, qc, fmt::format("{}: coefficients {}", name, j)));
    for (uint32_t t = 0; t < frames; ++t) c[static_cast<size_t>(j) * frames + t] = qc[t] * delta;
  }
  if (!r.at_end()) return Corrupt("{}: {} unexpected bytes at the end", name, r.remaining());
  Sequence out;
  out.info.frame_count = frames;
  out.info.vertex_count = n;
  out.connectivity = conn.connectivity;
  out.positions.resize(rows * frames);
  std::vector<double> x(rows);
  for (uint32_t t = 0; t < frames; ++t) {
    x = mean;
    for (uint16_t j = 0; j < k; ++j) {
      const double cj = c[static_cast<size_t>(j) * frames + t];
      if (cj == 0) continue;
      const double* uj = &u[j * rows];
      for (size_t i = 0; i < rows; ++i) x[i] += uj[i] * cj;
    }
    std::span<float> dst = out.frame(t);
    for (size_t i = 0; i < rows; ++i) dst[i] = static_cast<float>(x[i]);
  }
  return out;
}

}  // namespace meshseq::rd
