#pragma once
// Shared helpers for the test binaries: temporary directories and small file helpers. Running the
// CLI as a process is in cli_support.hpp (CLI test binaries only).
#include <filesystem>
#include <string>

namespace hapticloc::testing {

/// A fresh directory under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

void write_text(const std::string& path, const std::string& text);
std::string read_text(const std::string& path);

}  // namespace hapticloc::testing
