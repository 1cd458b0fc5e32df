#include "hapticloc/io/paths.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

void require_input_file(const std::string& path) {
  if (path == "-") return;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    throw InputError(path, 0, "", err == ENOENT ? "no such file" : std::string("cannot open: ") + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path, 0, "", "is a directory, expected a file");
  // O_NONBLOCK: opening a FIFO without a writer must not hang the check.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK);
  if (fd < 0) {
    const int err = errno;
    throw InputError(path, 0, "", std::string("cannot open: ") + std::strerror(err));
  }
  ::close(fd);
}

bool same_file(const std::string& a, const std::string& b) {
  struct stat sa {}, sb {};
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  std::error_code ea, eb;
  const auto ca = std::filesystem::weakly_canonical(a, ea), cb = std::filesystem::weakly_canonical(b, eb);
  return !ea && !eb && ca == cb;
}

void refuse_outputs_over_inputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  for (const auto& o : outputs) {
    if (o.path.empty() || o.path == "-") continue;
    for (const auto& i : inputs) {
      if (i.path.empty() || i.path == "-") continue;
      std::error_code ec;
      if (!std::filesystem::exists(i.path, ec)) continue;
      // Devices (/dev/null as an input and an output) are not files an output could destroy.
      struct stat st {};
      if (::stat(i.path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) continue;
      if (same_file(o.path, i.path))
        throw ConfigError(o.role + " '" + o.path + "' is the same file as the input " + i.role + " '" + i.path +
                          "'; refusing to overwrite an input (choose another output path)");
    }
  }
}

}  // namespace hapticloc
