#include "meshseq/core/file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

namespace meshseq {

Status MemoryByteSource::read_at(uint64_t offset, std::span<uint8_t> dst) const {
  if (offset > bytes_.size() || dst.size() > bytes_.size() - offset) {
    return Truncated("{}: truncated: need {} bytes at offset {}, have {}", name_, dst.size(), offset, bytes_.size());
  }
  if (!dst.empty()) std::memcpy(dst.data(), bytes_.data() + offset, dst.size());
  return {};
}

InputFile::InputFile(InputFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), size_(other.size_), path_(std::move(other.path_)) {}

InputFile& InputFile::operator=(InputFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    size_ = other.size_;
    path_ = std::move(other.path_);
  }
  return *this;
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

StatusOr<InputFile> InputFile::open(const std::string& path) {
  InputFile f;
  f.path_ = path;
  f.fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (f.fd_ < 0) return IoError("{}: cannot open: {}", path, std::strerror(errno));
  struct stat st {};
  if (::fstat(f.fd_, &st) != 0) return IoError("{}: cannot stat: {}", path, std::strerror(errno));
  if (S_ISDIR(st.st_mode)) return IoError("{}: is a directory, expected a file", path);
  if (!S_ISREG(st.st_mode)) return IoError("{}: not a regular file", path);
  f.size_ = static_cast<uint64_t>(st.st_size);
  return f;
}

Status InputFile::read_at(uint64_t offset, std::span<uint8_t> dst) const {
  if (offset > size_ || dst.size() > size_ - offset) {
    return Truncated("{}: truncated: need {} bytes at offset {}, file has {}", path_, dst.size(), offset, size_);
  }
  size_t done = 0;
  while (done < dst.size()) {
    ssize_t n = ::pread(fd_, dst.data() + done, dst.size() - done, static_cast<off_t>(offset + done));
    if (n < 0) {
      if (errno == EINTR) continue;
      return IoError("{}: read error at offset {}: {}", path_, offset + done, std::strerror(errno));
    }
    if (n == 0) {
      return Truncated("{}: truncated: file ended at offset {} (it shrank while reading)", path_, offset + done);
    }
    done += static_cast<size_t>(n);
  }
  return {};
}

StatusOr<std::vector<uint8_t>> read_file(const std::string& path, uint64_t max_bytes) {
  MESHSEQ_ASSIGN_OR_RETURN(InputFile f, InputFile::open(path));
  if (f.size() > max_bytes) {
    return LimitExceeded("{}: file of {} bytes is larger than the limit of {}", path, f.size(), max_bytes);
  }
  return no_throw(path, [&]() -> StatusOr<std::vector<uint8_t>> {
    std::vector<uint8_t> bytes(static_cast<size_t>(f.size()));
    MESHSEQ_RETURN_IF_ERROR(f.read_at(0, bytes));
    return bytes;
  });
}

bool path_exists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

Status check_output_path(const std::string& path, bool overwrite) {
  if (!overwrite && path_exists(path)) {
    return InvalidArgument("{}: output exists (use -y to overwrite)", path);
  }
  return {};
}

AtomicOutput::AtomicOutput(AtomicOutput&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)),
      path_(std::move(other.path_)),
      temp_path_(std::move(other.temp_path_)),
      overwrite_(other.overwrite_),
      written_(other.written_) {}

AtomicOutput& AtomicOutput::operator=(AtomicOutput&& other) noexcept {
  if (this != &other) {
    abandon();
    file_ = std::exchange(other.file_, nullptr);
    path_ = std::move(other.path_);
    temp_path_ = std::move(other.temp_path_);
    overwrite_ = other.overwrite_;
    written_ = other.written_;
  }
  return *this;
}

AtomicOutput::~AtomicOutput() { abandon(); }

void AtomicOutput::abandon() {
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
    ::unlink(temp_path_.c_str());
  }
}

StatusOr<AtomicOutput> AtomicOutput::create(const std::string& path, bool overwrite) {
  MESHSEQ_RETURN_IF_ERROR(check_output_path(path, overwrite));
  std::filesystem::path p(path);
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec)) {
    return IoError("{}: is a directory, cannot write a file there", path);
  }
  std::string dir = p.parent_path().empty() ? std::string(".") : p.parent_path().string();
  std::string tmpl = dir + "/." + p.filename().string() + ".tmp-XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  int fd = ::mkstemp(buf.data());
  if (fd < 0) return IoError("{}: cannot create a file in {}: {}", path, dir, std::strerror(errno));
  // mkstemp creates 0600; outputs get the usual permissions (0666 & ~umask).
  mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  AtomicOutput out;
  out.file_ = ::fdopen(fd, "wb");
  if (!out.file_) {
    ::close(fd);
    ::unlink(buf.data());
    return IoError("{}: cannot open temporary file: {}", path, std::strerror(errno));
  }
  out.path_ = path;
  out.temp_path_ = buf.data();
  out.overwrite_ = overwrite;
  return out;
}

Status AtomicOutput::write(std::span<const uint8_t> bytes) {
  if (!file_) return Internal("{}: write after commit", path_);
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    return IoError("{}: write failed at offset {}: {}", path_, written_, std::strerror(errno));
  }
  written_ += bytes.size();
  return {};
}

Status AtomicOutput::commit() {
  if (!file_) return Internal("{}: commit twice", path_);
  bool ok = std::fflush(file_) == 0;
  ok = (std::fclose(file_) == 0) && ok;
  file_ = nullptr;
  if (!ok) {
    ::unlink(temp_path_.c_str());
    return IoError("{}: write failed: {}", path_, std::strerror(errno));
  }
  // The target may have appeared since create(): still honour no-overwrite.
  if (!overwrite_ && path_exists(path_)) {
    ::unlink(temp_path_.c_str());
    return InvalidArgument("{}: output exists (use -y to overwrite)", path_);
  }
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    int err = errno;
    ::unlink(temp_path_.c_str());
    return IoError("{}: cannot rename temporary file into place: {}", path_, std::strerror(err));
  }
  return {};
}

Status write_file_atomic(const std::string& path, std::span<const uint8_t> bytes, bool overwrite) {
  MESHSEQ_ASSIGN_OR_RETURN(AtomicOutput out, AtomicOutput::create(path, overwrite));
  MESHSEQ_RETURN_IF_ERROR(out.write(bytes));
  return out.commit();
}

}  // namespace meshseq
