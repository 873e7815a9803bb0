// Files: random-access input with bounds checked against the file size, and
// atomic output (written to a temporary file in the same folder, renamed over
// the target only when complete, so a failed run never destroys an existing
// output and never leaves a half-written one).
#pragma once

#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "meshseq/core/status.h"

namespace meshseq {

// Random-access bytes with a known size: a file or a buffer in memory.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual uint64_t size() const = 0;
  // Reads exactly dst.size() bytes at `offset`; Truncated (naming the
  // offset and the size) when the source is shorter.
  virtual Status read_at(uint64_t offset, std::span<uint8_t> dst) const = 0;
  // The name used in messages (the path).
  virtual const std::string& name() const = 0;
};

class MemoryByteSource final : public ByteSource {
 public:
  MemoryByteSource(std::span<const uint8_t> bytes, std::string name) : bytes_(bytes), name_(std::move(name)) {}
  uint64_t size() const override { return bytes_.size(); }
  Status read_at(uint64_t offset, std::span<uint8_t> dst) const override;
  const std::string& name() const override { return name_; }

 private:
  std::span<const uint8_t> bytes_;
  std::string name_;
};

class InputFile final : public ByteSource {
 public:
  InputFile() = default;
  InputFile(InputFile&& other) noexcept;
  InputFile& operator=(InputFile&& other) noexcept;
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  ~InputFile();

  static StatusOr<InputFile> open(const std::string& path);

  const std::string& path() const { return path_; }
  const std::string& name() const override { return path_; }
  uint64_t size() const override { return size_; }
  Status read_at(uint64_t offset, std::span<uint8_t> dst) const override;

 private:
  int fd_ = -1;
  uint64_t size_ = 0;
  std::string path_;
};

// Whole-file read, refusing files larger than max_bytes.
StatusOr<std::vector<uint8_t>> read_file(const std::string& path, uint64_t max_bytes = uint64_t{1} << 34);

bool path_exists(const std::string& path);

// Refuses an existing output unless `overwrite` (the CLI's -y).
Status check_output_path(const std::string& path, bool overwrite);

class AtomicOutput {
 public:
  AtomicOutput() = default;
  AtomicOutput(AtomicOutput&& other) noexcept;
  AtomicOutput& operator=(AtomicOutput&& other) noexcept;
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  // Removes the temporary file unless commit() succeeded.
  ~AtomicOutput();

  // Creates the temporary file next to `path`. With overwrite == false an
  // existing `path` is refused here, before any work is done.
  static StatusOr<AtomicOutput> create(const std::string& path, bool overwrite);

  const std::string& path() const { return path_; }
  uint64_t bytes_written() const { return written_; }
  Status write(std::span<const uint8_t> bytes);
  Status write(const void* data, size_t n) {
    return write(std::span<const uint8_t>(static_cast<const uint8_t*>(data), n));
  }
  // Flushes, closes and renames the temporary file over `path`.
  Status commit();
  // Removes the temporary file now (also done by the destructor).
  void abandon();

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  std::string temp_path_;
  bool overwrite_ = false;
  uint64_t written_ = 0;
};

// Writes a whole buffer atomically.
Status write_file_atomic(const std::string& path, std::span<const uint8_t> bytes, bool overwrite);

}  // namespace meshseq
