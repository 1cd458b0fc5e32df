#pragma once
// Shared helpers for the test binaries: temporary directories and running the CLI as a process.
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

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs the built `hapticloc` binary with `args` (a shell-quoted string), optional stdin file.
CliResult run_cli(const std::string& args, const std::string& stdin_file = "");

void write_text(const std::string& path, const std::string& text);
std::string read_text(const std::string& path);

}  // namespace hapticloc::testing
