#include "fuzz_common.h"

#include <unistd.h>

#include <filesystem>

#include "fuzz_targets.h"

namespace meshseq::fuzz {
namespace {

class TempFolder {
 public:
  TempFolder() {
    std::error_code ec;
    path_ = std::filesystem::temp_directory_path(ec) / fmt::format("meshseq-fuzz-{}", ::getpid());
    std::filesystem::create_directories(path_, ec);
  }
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace

std::string write_temp_file(const std::string& name, std::span<const uint8_t> bytes) {
  static TempFolder folder;
  const std::string path = (folder.path() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  FUZZ_CHECK(f != nullptr, "cannot create {}", path);
  const size_t written = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), f);
  FUZZ_CHECK(std::fclose(f) == 0 && written == bytes.size(), "cannot write {}", path);
  return path;
}

std::span<const Target> all_targets() {
  static constexpr Target kTargets[] = {
      {"msq_decoder", &msq_decoder}, {"entropy", &entropy},       {"connectivity", &connectivity},
      {"pc2_reader", &pc2_reader},   {"mdd_reader", &mdd_reader}, {"obj_reader", &obj_reader},
      {"gltf_reader", &gltf_reader}, {"roundtrip", &roundtrip},   {"c_api", &c_api},
  };
  return kTargets;
}

}  // namespace meshseq::fuzz
