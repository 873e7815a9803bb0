// `meshseq view`: the static server (only its table, 127.0.0.1, Host check)
// and the command end to end (started on a free port, the page and the files
// fetched and compared byte for byte, stopped with SIGINT).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "meshseq/io/formats.h"
#include "meshseq/meshseq.h"
#include "meshseq/sample/sample.h"
#include "meshseq/testing/testing.h"
#include "static_server.h"

namespace meshseq {
namespace {

using cli::ServedFiles;
using cli::StaticServer;
using testing::TempDir;

struct Response {
  int status = 0;
  std::string head, body;
};

// One HTTP request to 127.0.0.1:port; `host` is the Host header ("" for the right one).
Response http(uint16_t port, const std::string& method, const std::string& target, std::string host = "") {
  Response r;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return r;
  }
  if (host.empty()) host = "127.0.0.1:" + std::to_string(port);
  const std::string req = method + " " + target + " HTTP/1.1\r\nHost: " + host + "\r\nConnection: close\r\n\r\n";
  EXPECT_EQ(::send(fd, req.data(), req.size(), MSG_NOSIGNAL), static_cast<ssize_t>(req.size()));
  std::string all;
  char buf[65536];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) all.append(buf, static_cast<size_t>(n));
  ::close(fd);
  const size_t split = all.find("\r\n\r\n");
  if (split == std::string::npos) return r;
  r.head = all.substr(0, split);
  r.body = all.substr(split + 4);
  if (r.head.size() > 12) r.status = std::stoi(r.head.substr(9, 3));
  return r;
}

std::string bytes_of(const std::string& path) {
  std::vector<uint8_t> b = testing::read_bytes(path);
  return {b.begin(), b.end()};
}

TEST(StaticServer, ServesOnlyItsTable) {
  TempDir dir;
  testing::write_bytes(dir.file("a.txt"), {'h', 'i', '\n'});
  std::vector<uint8_t> big(300000);
  for (size_t i = 0; i < big.size(); ++i) big[i] = static_cast<uint8_t>(i * 7919 >> 3);
  testing::write_bytes(dir.file("big.bin"), big);
  testing::write_bytes(dir.file("secret.txt"), {'n', 'o'});
  ServedFiles files;
  files["/index.html"] = {dir.file("a.txt"), cli::content_type_for("index.html")};
  files["/sub/big file.bin"] = {dir.file("big.bin"), cli::content_type_for("big.bin")};
  auto server = StaticServer::start(files, 0);
  ASSERT_TRUE(server.ok()) << server.status().message();
  const uint16_t port = (*server)->port();
  ASSERT_NE(port, 0);
  std::thread thread([&] { (*server)->run(); });

  Response r = http(port, "GET", "/");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, "hi\n");
  EXPECT_NE(r.head.find("Content-Type: text/html"), std::string::npos) << r.head;
  r = http(port, "GET", "/sub/big%20file.bin?x=1");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, std::string(big.begin(), big.end()));
  r = http(port, "HEAD", "/index.html");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, "");
  EXPECT_NE(r.head.find("Content-Length: 3"), std::string::npos);
  // Nothing outside the table, however the path is spelled.
  for (const char* bad : {"/secret.txt", "/../secret.txt", "/sub/../index.html", "/%2e%2e/secret.txt",
                          "/sub%2f..%2fsecret.txt", "/index.html%00", "/%zz", "//index.html", "index.html"}) {
    EXPECT_EQ(http(port, "GET", bad).status, 404) << bad;
  }
  EXPECT_EQ(http(port, "POST", "/index.html").status, 405);
  // DNS rebinding: a page of another origin resolving to 127.0.0.1.
  EXPECT_EQ(http(port, "GET", "/", "evil.example:" + std::to_string(port)).status, 403);
  EXPECT_EQ(http(port, "GET", "/", "localhost:" + std::to_string(port)).status, 200);
  (*server)->stop();
  thread.join();
}

TEST(StaticServer, Helpers) {
  EXPECT_EQ(cli::url_decode("/a%20b%2Fc").value(), "/a b/c");
  EXPECT_FALSE(cli::url_decode("/a%2").has_value());
  EXPECT_FALSE(cli::url_decode("/a%00").has_value());
  EXPECT_EQ(cli::url_encode("chicken 1&2.msq"), "chicken%201%262.msq");
  EXPECT_EQ(cli::content_type_for("x.WASM"), "application/wasm");
  EXPECT_EQ(cli::content_type_for("MSQWorker.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(cli::content_type_for("x.msq"), "application/octet-stream");
}

// A fake built viewer: the files `meshseq view` checks for.
void make_fake_viewer(const std::filesystem::path& root) {
  for (const char* f :
       {"index.html", "viewer.js", "msq.js", "three/MSQLoader.js", "three/MSQPlayer.js", "three/MSQWorker.js",
        "three/pack_decoder.mjs", "dist/msq_wasm.js", "dist/msq_wasm.wasm", "dist/mt/msq_wasm_mt.mjs",
        "dist/mt/msq_wasm_mt.worker.js", "dist/mt/msq_wasm_mt.wasm", "dist/mt/package.json",
        "node_modules/three/build/three.module.js", "node_modules/three/examples/jsm/controls/OrbitControls.js"}) {
    std::filesystem::create_directories((root / f).parent_path());
    testing::write_bytes((root / f).string(), {'/', '/', ' ', static_cast<uint8_t>(f[0])});
  }
  testing::write_bytes((root / "package.json").string(), {'{', '}'});  // present but not served
}

struct Sample {
  std::string msq, glb;
};

Sample write_sample(const TempDir& dir) {
  Sequence s = make_sample_animation({12, 8, 20});
  auto src = make_memory_source(s);
  Sample out{dir.file("my sample.msq"), dir.file("orig.glb")};
  auto sink = io::open_sink(out.glb, s.info, &s.connectivity);
  EXPECT_TRUE(sink.ok());
  EXPECT_TRUE(copy_frames(*src, **sink).ok());
  EXPECT_TRUE(encode_file(*src, {}, out.msq, true).ok());
  return out;
}

// Starts `meshseq view ARGS`, returns its pid and the first line it prints.
pid_t start_view(const std::vector<std::string>& args, std::string* first_line) {
  int out[2];
  EXPECT_EQ(::pipe(out), 0);
  const char* env_bin = std::getenv("MESHSEQ_BINARY");
  const std::string binary = env_bin != nullptr ? env_bin : MESHSEQ_TEST_BINARY;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], 1);
    ::close(out[0]);
    std::vector<char*> argv{const_cast<char*>(binary.c_str()), const_cast<char*>("view")};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(out[1]);
  std::string line;
  char c;
  while (::read(out[0], &c, 1) == 1 && c != '\n') line.push_back(c);
  ::close(out[0]);
  *first_line = line;
  return pid;
}

int stop_view(pid_t pid) {
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ViewCommand, ServesTheViewerAndTheFiles) {
  TempDir dir;
  const Sample s = write_sample(dir);
  make_fake_viewer(dir.path() / "viewer");
  std::string line;
  const pid_t pid = start_view({"-i", s.msq, "--ref", s.glb, "--viewer", dir.file("viewer")}, &line);
  // meshseq: viewer at
  // http://127.0.0.1:PORT/index.html?msq=files/msq/my%20sample.msq&ref=files/ref/orig.glb
  const std::string prefix = "meshseq: viewer at http://127.0.0.1:";
  ASSERT_EQ(line.rfind(prefix, 0), 0u) << line;
  const uint16_t port = static_cast<uint16_t>(std::stoi(line.substr(prefix.size())));
  const std::string path = line.substr(line.find('/', prefix.size()));
  EXPECT_NE(path.find("?msq=files/msq/my%20sample.msq&ref=files/ref/orig.glb"), std::string::npos) << path;

  EXPECT_EQ(http(port, "GET", path).body, bytes_of(dir.file("viewer/index.html")));
  EXPECT_EQ(http(port, "GET", "/dist/msq_wasm.wasm").body, bytes_of(dir.file("viewer/dist/msq_wasm.wasm")));
  Response r = http(port, "GET", "/dist/msq_wasm.wasm");
  EXPECT_NE(r.head.find("application/wasm"), std::string::npos);
  // Cross-origin isolated pages (SharedArrayBuffer: the threaded decoder).
  EXPECT_NE(r.head.find("Cross-Origin-Opener-Policy: same-origin\r\n"), std::string::npos) << r.head;
  EXPECT_NE(r.head.find("Cross-Origin-Embedder-Policy: require-corp\r\n"), std::string::npos) << r.head;
  // The threaded variant, its pool workers' script, not its package.json.
  r = http(port, "GET", "/dist/mt/msq_wasm_mt.mjs");
  EXPECT_EQ(r.body, bytes_of(dir.file("viewer/dist/mt/msq_wasm_mt.mjs")));
  EXPECT_NE(r.head.find("text/javascript"), std::string::npos);
  EXPECT_EQ(http(port, "GET", "/dist/mt/msq_wasm_mt.worker.js").status, 200);
  EXPECT_EQ(http(port, "GET", "/dist/mt/msq_wasm_mt.wasm").status, 200);
  EXPECT_EQ(http(port, "GET", "/dist/mt/package.json").status, 404);
  EXPECT_EQ(http(port, "GET", "/node_modules/three/examples/jsm/controls/OrbitControls.js").status, 200);
  EXPECT_EQ(http(port, "GET", "/three/MSQWorker.js").body, bytes_of(dir.file("viewer/three/MSQWorker.js")));
  EXPECT_EQ(http(port, "GET", "/three/pack_decoder.mjs").status, 404);
  r = http(port, "GET", "/files/msq/my%20sample.msq");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, bytes_of(s.msq));
  r = http(port, "GET", "/files/ref/orig.glb");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, bytes_of(s.glb));
  EXPECT_EQ(http(port, "GET", "/package.json").status, 404);
  EXPECT_EQ(http(port, "GET", "/files/msq/../ref/orig.glb").status, 404);
  EXPECT_EQ(stop_view(pid), 0);
}

TEST(ViewCommand, ClearErrors) {
  TempDir dir;
  const Sample s = write_sample(dir);
  std::filesystem::create_directories(dir.path() / "empty");
  auto r = testing::run_meshseq({"view", "-i", s.msq, "--viewer", dir.file("empty")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("the web viewer is not built"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("scripts/build_wasm.sh"), std::string::npos) << r.err;
  r = testing::run_meshseq({"view", "-i", s.glb});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = testing::run_meshseq({"view", "-i", dir.file("missing.msq")});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("missing.msq"), std::string::npos) << r.err;
  // An original of another size is refused before anything is served.
  Sequence other = make_sample_animation({12, 8, 21});
  auto src = make_memory_source(other);
  auto sink = io::open_sink(dir.file("other.pc2"), other.info, nullptr);
  ASSERT_TRUE(sink.ok());
  ASSERT_TRUE(copy_frames(*src, **sink).ok());
  r = testing::run_meshseq({"view", "-i", s.msq, "--ref", dir.file("other.pc2")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("21 frames"), std::string::npos) << r.err;
  // Port already taken.
  auto taken = StaticServer::start({}, 0);
  ASSERT_TRUE(taken.ok());
  make_fake_viewer(dir.path() / "viewer");
  r = testing::run_meshseq(
      {"view", "-i", s.msq, "--viewer", dir.file("viewer"), "--port", std::to_string((*taken)->port())});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot listen"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace meshseq
