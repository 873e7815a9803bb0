// A tiny static HTTP/1.1 server for `meshseq view`: serves a fixed table of
// files on 127.0.0.1 and nothing else.
//
// Safety: the table maps exact URL paths to files chosen by the caller; a
// request path is percent-decoded and looked up in the table, never joined to
// a folder, so no request can reach a file outside it ("/../x", "%2e%2e" are
// just missing keys). The socket is bound to 127.0.0.1 only, and requests
// whose Host is not 127.0.0.1 or localhost (with the port) are refused, so a
// web page elsewhere cannot read the files through DNS rebinding. GET and HEAD
// only; one request per connection; timeouts on slow clients.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "meshseq/core/status.h"

namespace meshseq::cli {

struct ServedFile {
  std::string path;          // on disk
  std::string content_type;  // e.g. "text/javascript"
};

// URL path ("/index.html") -> file.
using ServedFiles = std::map<std::string, ServedFile>;

// The Content-Type for a file name, by extension (application/octet-stream
// when unknown).
std::string content_type_for(std::string_view name);

// Percent-decodes a URL path; nullopt for a malformed escape or a NUL byte.
std::optional<std::string> url_decode(std::string_view path);

// Percent-encodes a file name for use in a URL path or query.
std::string url_encode(std::string_view text);

class StaticServer {
 public:
  // Binds 127.0.0.1:port (port 0: a free port the system picks) and listens.
  static StatusOr<std::unique_ptr<StaticServer>> start(ServedFiles files, uint16_t port);
  ~StaticServer();
  StaticServer(const StaticServer&) = delete;
  StaticServer& operator=(const StaticServer&) = delete;

  uint16_t port() const { return port_; }
  // Serves until stop(); returns when every connection is closed.
  void run();
  // Makes run() return. Async-signal-safe (writes one byte to a pipe), so a
  // SIGINT handler may call it.
  void stop() const;

 private:
  StaticServer() = default;
  void serve_connection(int fd);
  void respond(int fd, const std::string& request_head);
  void reap_finished();

  ServedFiles files_;
  int listen_fd_ = -1;
  int wake_read_ = -1, wake_write_ = -1;
  uint16_t port_ = 0;
  std::mutex mutex_;
  std::set<int> open_fds_;
  struct Worker {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  std::vector<Worker> workers_;
};

}  // namespace meshseq::cli
