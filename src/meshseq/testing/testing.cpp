#include "meshseq/testing/testing.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>

namespace meshseq::testing {

TempDir::TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "meshseq-test-XXXXXX").string();
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  if (!::mkdtemp(buf.data())) throw std::runtime_error("mkdtemp failed");
  path_ = buf.data();
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string data_dir() {
  const char* env = std::getenv("MESHSEQ_DATA_DIR");
  std::string dir = env && *env ? env : MESHSEQ_DEFAULT_DATA_DIR;
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) ? dir : std::string();
}

std::string data_file(const std::string& relative) {
  std::string dir = data_dir();
  if (dir.empty()) return {};
  std::filesystem::path p = std::filesystem::path(dir) / relative;
  std::error_code ec;
  return std::filesystem::exists(p, ec) ? p.string() : std::string();
}

namespace {

std::string slurp_fd(int fd) {
  std::string s;
  char buf[65536];
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof buf)) > 0) s.append(buf, static_cast<size_t>(n));
  return s;
}

}  // namespace

CommandResult run_command(const std::vector<std::string>& argv) {
  CommandResult r;
  TempDir tmp;
  std::string out_path = tmp.file("stdout"), err_path = tmp.file("stderr");
  pid_t pid = ::fork();
  if (pid == 0) {
    int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ::dup2(out, 1);
    ::dup2(err, 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  int fo = ::open(out_path.c_str(), O_RDONLY), fe = ::open(err_path.c_str(), O_RDONLY);
  if (fo >= 0) {
    r.out = slurp_fd(fo);
    ::close(fo);
  }
  if (fe >= 0) {
    r.err = slurp_fd(fe);
    ::close(fe);
  }
  return r;
}

CommandResult run_meshseq(const std::vector<std::string>& args) {
  const char* bin = std::getenv("MESHSEQ_BINARY");
  std::vector<std::string> argv{bin && *bin ? bin : MESHSEQ_DEFAULT_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_command(argv);
}

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

Sequence make_wave_sequence(uint32_t nx, uint32_t ny, uint32_t frames, uint32_t seed) {
  Sequence s;
  s.info.frame_count = frames;
  s.info.vertex_count = nx * ny;
  s.info.frame_rate = 25.0;
  s.connectivity.vertex_count = nx * ny;
  for (uint32_t j = 0; j + 1 < ny; ++j) {
    for (uint32_t i = 0; i + 1 < nx; ++i) {
      uint32_t a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      s.connectivity.triangles.push_back({a, b, d});
      s.connectivity.triangles.push_back({a, d, c});
    }
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-0.002f, 0.002f);
  std::vector<float> rest(3 * size_t{nx} * ny);
  for (uint32_t j = 0; j < ny; ++j) {
    for (uint32_t i = 0; i < nx; ++i) {
      size_t v = size_t{j} * nx + i;
      rest[3 * v + 0] = static_cast<float>(i) / static_cast<float>(nx - 1) + jitter(rng);
      rest[3 * v + 1] = static_cast<float>(j) / static_cast<float>(ny - 1) + jitter(rng);
      rest[3 * v + 2] = jitter(rng);
    }
  }
  s.positions.resize(s.info.floats_per_frame() * frames);
  for (uint32_t k = 0; k < frames; ++k) {
    double t = 0.07 * k;
    auto f = s.frame(k);
    for (size_t v = 0; v < s.info.vertex_count; ++v) {
      double x = rest[3 * v], y = rest[3 * v + 1], z = rest[3 * v + 2];
      f[3 * v + 0] = static_cast<float>(x + 0.3 * t);
      f[3 * v + 1] = static_cast<float>(y + 0.05 * std::sin(3.0 * x + t));
      f[3 * v + 2] = static_cast<float>(z + 0.2 * std::sin(4.0 * x - 2.0 * t) * std::cos(3.0 * y + t));
    }
  }
  return s;
}

}  // namespace meshseq::testing
