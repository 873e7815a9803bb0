#include "static_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace meshseq::cli {

namespace {

constexpr size_t kMaxRequestHead = 16 * 1024;
constexpr int kClientTimeoutSeconds = 10;
constexpr size_t kMaxConnections = 32;

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

bool send_all(int fd, const char* data, size_t n) {
  while (n > 0) {
    const ssize_t sent = ::send(fd, data, n, MSG_NOSIGNAL);
    if (sent < 0 && errno == EINTR) continue;
    if (sent <= 0) return false;
    data += sent;
    n -= static_cast<size_t>(sent);
  }
  return true;
}

bool send_all(int fd, std::string_view s) { return send_all(fd, s.data(), s.size()); }

void send_error(int fd, int code, std::string_view reason) {
  const std::string body = fmt::format("{} {}\n", code, reason);
  send_all(fd, fmt::format("HTTP/1.1 {} {}\r\nContent-Type: text/plain; charset=utf-8\r\nContent-Length: {}\r\n"
                           "Cache-Control: no-store\r\nConnection: close\r\n\r\n{}",
                           code, reason, body.size(), body));
}

// The value of header `name` (lowercase) in a request head, or "".
std::string header_value(const std::string& head, std::string_view name) {
  size_t pos = head.find("\r\n");
  while (pos != std::string::npos && pos + 2 < head.size()) {
    const size_t start = pos + 2;
    const size_t end = head.find("\r\n", start);
    const std::string_view line(head.data() + start, (end == std::string::npos ? head.size() : end) - start);
    const size_t colon = line.find(':');
    if (colon != std::string_view::npos && lower(line.substr(0, colon)) == name) {
      std::string_view v = line.substr(colon + 1);
      while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.remove_prefix(1);
      while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
      return std::string(v);
    }
    pos = end;
  }
  return {};
}

}  // namespace

std::string content_type_for(std::string_view name) {
  const size_t dot = name.rfind('.');
  const std::string ext = dot == std::string_view::npos ? "" : lower(name.substr(dot + 1));
  if (ext == "html") return "text/html; charset=utf-8";
  if (ext == "js" || ext == "mjs") return "text/javascript; charset=utf-8";
  if (ext == "css") return "text/css; charset=utf-8";
  if (ext == "json") return "application/json";
  if (ext == "wasm") return "application/wasm";
  if (ext == "png") return "image/png";
  if (ext == "svg") return "image/svg+xml";
  if (ext == "glb") return "model/gltf-binary";
  if (ext == "gltf") return "model/gltf+json";
  if (ext == "obj" || ext == "txt" || ext == "md") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

std::optional<std::string> url_decode(std::string_view path) {
  std::string out;
  out.reserve(path.size());
  for (size_t i = 0; i < path.size(); ++i) {
    char c = path[i];
    if (c == '%') {
      if (i + 2 >= path.size() || !std::isxdigit(static_cast<unsigned char>(path[i + 1])) ||
          !std::isxdigit(static_cast<unsigned char>(path[i + 2]))) {
        return std::nullopt;
      }
      c = static_cast<char>(std::stoi(std::string(path.substr(i + 1, 2)), nullptr, 16));
      i += 2;
    }
    if (c == '\0') return std::nullopt;
    out.push_back(c);
  }
  return out;
}

std::string url_encode(std::string_view text) {
  std::string out;
  for (unsigned char c : text) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out.push_back(static_cast<char>(c));
    } else {
      out += fmt::format("%{:02X}", c);
    }
  }
  return out;
}

StatusOr<std::unique_ptr<StaticServer>> StaticServer::start(ServedFiles files, uint16_t port) {
  std::unique_ptr<StaticServer> s(new StaticServer());
  s->files_ = std::move(files);
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC | O_NONBLOCK) != 0) return IoError("pipe: {}", std::strerror(errno));
  s->wake_read_ = pipe_fds[0];
  s->wake_write_ = pipe_fds[1];
  s->listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (s->listen_fd_ < 0) return IoError("socket: {}", std::strerror(errno));
  const int one = 1;
  ::setsockopt(s->listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // 127.0.0.1 only, never all interfaces
  if (::bind(s->listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    return IoError("cannot listen on 127.0.0.1:{}: {}", port, std::strerror(errno));
  }
  if (::listen(s->listen_fd_, 64) != 0) return IoError("listen: {}", std::strerror(errno));
  socklen_t len = sizeof addr;
  if (::getsockname(s->listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    return IoError("getsockname: {}", std::strerror(errno));
  }
  s->port_ = ntohs(addr.sin_port);
  return s;
}

StaticServer::~StaticServer() {
  for (Worker& w : workers_) {
    if (w.thread.joinable()) w.thread.join();
  }
  for (int fd : {listen_fd_, wake_read_, wake_write_}) {
    if (fd >= 0) ::close(fd);
  }
}

void StaticServer::stop() const {
  const char byte = 1;
  [[maybe_unused]] ssize_t n = ::write(wake_write_, &byte, 1);
}

void StaticServer::reap_finished() {
  std::erase_if(workers_, [](Worker& w) {
    if (!w.done->load()) return false;
    w.thread.join();
    return true;
  });
}

void StaticServer::run() {
  for (;;) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {wake_read_, POLLIN, 0}};
    const int r = ::poll(fds, 2, 1000);
    if (r < 0 && errno != EINTR) break;
    if (fds[1].revents != 0) break;
    reap_finished();
    if (r <= 0 || (fds[0].revents & POLLIN) == 0) continue;
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    if (workers_.size() >= kMaxConnections) {
      send_error(fd, 503, "Service Unavailable");
      ::close(fd);
      continue;
    }
    timeval tv{kClientTimeoutSeconds, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    {
      std::lock_guard lock(mutex_);
      open_fds_.insert(fd);
    }
    auto done = std::make_shared<std::atomic<bool>>(false);
    workers_.push_back({std::thread([this, fd, done] {
                          serve_connection(fd);
                          done->store(true);
                        }),
                        done});
  }
  // Stopping: wake every connection still open, then wait for them.
  {
    std::lock_guard lock(mutex_);
    for (int fd : open_fds_) ::shutdown(fd, SHUT_RDWR);
  }
  for (Worker& w : workers_) w.thread.join();
  workers_.clear();
}

void StaticServer::serve_connection(int fd) {
  std::string head;
  char buf[4096];
  while (head.find("\r\n\r\n") == std::string::npos) {
    if (head.size() > kMaxRequestHead) {
      send_error(fd, 431, "Request Header Fields Too Large");
      head.clear();
      break;
    }
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      head.clear();
      break;
    }
    head.append(buf, static_cast<size_t>(n));
  }
  if (!head.empty()) respond(fd, head);
  {
    std::lock_guard lock(mutex_);
    open_fds_.erase(fd);
  }
  ::close(fd);
}

void StaticServer::respond(int fd, const std::string& head) {
  // Request line: METHOD SP target SP HTTP/x.y
  const size_t eol = head.find("\r\n");
  const std::string line = head.substr(0, eol);
  const size_t sp1 = line.find(' ');
  const size_t sp2 = sp1 == std::string::npos ? std::string::npos : line.find(' ', sp1 + 1);
  if (sp2 == std::string::npos || line.compare(sp2 + 1, 5, "HTTP/") != 0) {
    send_error(fd, 400, "Bad Request");
    return;
  }
  const std::string method = line.substr(0, sp1);
  std::string target = line.substr(sp1 + 1, sp2 - sp1 - 1);
  if (method != "GET" && method != "HEAD") {
    send_error(fd, 405, "Method Not Allowed");
    return;
  }
  const std::string host = lower(header_value(head, "host"));
  const std::string port = std::to_string(port_);
  if (host != "127.0.0.1:" + port && host != "localhost:" + port) {
    send_error(fd, 403, "Forbidden");
    return;
  }
  target = target.substr(0, target.find_first_of("?#"));
  std::optional<std::string> path = url_decode(target);
  if (path && *path == "/") path = "/index.html";
  const auto it = path ? files_.find(*path) : files_.end();
  if (it == files_.end()) {
    send_error(fd, 404, "Not Found");
    return;
  }
  const int file = ::open(it->second.path.c_str(), O_RDONLY | O_CLOEXEC);
  struct stat st {};
  if (file < 0 || ::fstat(file, &st) != 0 || !S_ISREG(st.st_mode)) {
    if (file >= 0) ::close(file);
    send_error(fd, 404, "Not Found");
    return;
  }
  const std::string response_head = fmt::format(
      "HTTP/1.1 200 OK\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: no-store\r\n"
      "X-Content-Type-Options: nosniff\r\nCross-Origin-Opener-Policy: same-origin\r\n"
      "Cross-Origin-Embedder-Policy: require-corp\r\nConnection: close\r\n\r\n",
      it->second.content_type, st.st_size);
  if (send_all(fd, response_head) && method == "GET") {
    std::vector<char> chunk(1 << 16);
    for (;;) {
      const ssize_t n = ::read(file, chunk.data(), chunk.size());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0 || !send_all(fd, chunk.data(), static_cast<size_t>(n))) break;
    }
  }
  ::close(file);
}

}  // namespace meshseq::cli
