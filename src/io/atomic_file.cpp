#include "hapticloc/io/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

AtomicFile::AtomicFile(std::string path, bool binary)
    : path_(std::move(path)), tmp_(path_ + ".tmp." + std::to_string(::getpid())) {
  // Always binary on disk: text mode would only matter on platforms that rewrite '\n'.
  (void)binary;
  out_.open(tmp_, std::ios::out | std::ios::trunc | std::ios::binary);
  if (!out_) {
    const int err = errno;
    throw InputError(path_, 0, "", std::string("cannot write (temporary ") + tmp_ + "): " + std::strerror(err));
  }
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  if (out_.is_open()) out_.close();
  std::remove(tmp_.c_str());
}

void AtomicFile::commit() {
  if (committed_) return;
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) {
    std::remove(tmp_.c_str());
    throw InputError(path_, 0, "", "write failed (disk full?)");
  }
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp_.c_str());
    throw InputError(path_, 0, "", std::string("cannot rename the temporary file into place: ") + std::strerror(err));
  }
  committed_ = true;
}

}  // namespace hapticloc
