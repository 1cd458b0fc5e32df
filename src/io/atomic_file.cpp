#include "hapticloc/io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

namespace {

// fsync, retried on EINTR. Returns 0 or the errno of the failure.
int fsync_fd(int fd) {
  while (::fsync(fd) != 0) {
    if (errno != EINTR) return errno;
  }
  return 0;
}

// Opens `path` with `flags`, fsyncs and closes it. Returns 0 or the errno of the first failure.
// `allow_unsupported`: a directory on a file system that cannot sync directories (EINVAL/ENOTSUP) is
// not an error (the rename is then as durable as that file system makes it).
int sync_path(const std::string& path, int flags, bool allow_unsupported) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return errno;
  int err = fsync_fd(fd);
  if (allow_unsupported && (err == EINVAL || err == ENOTSUP)) err = 0;
  // Linux releases the descriptor even when close fails; never retry it.
  if (::close(fd) != 0 && err == 0) err = errno;
  return err;
}

}  // namespace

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
  // The data reaches the disk before the name points at it: without this a power cut after the
  // rename can leave PATH naming an empty or partial file.
  if (const int err = sync_path(tmp_, O_RDONLY, false); err != 0) {
    std::remove(tmp_.c_str());
    throw InputError(path_, 0, "", std::string("cannot flush the temporary file to disk: ") + std::strerror(err));
  }
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp_.c_str());
    throw InputError(path_, 0, "", std::string("cannot rename the temporary file into place: ") + std::strerror(err));
  }
  committed_ = true;  // the temporary is gone: nothing left for the destructor
  // The rename is a change of the directory: sync it so the new name survives a power cut.
  const std::filesystem::path parent = std::filesystem::path(path_).parent_path();
  const std::string dir = parent.empty() ? std::string(".") : parent.string();
  if (const int err = sync_path(dir, O_RDONLY | O_DIRECTORY, true); err != 0)
    throw InputError(path_, 0, "", std::string("cannot flush the directory ") + dir + " to disk: " + std::strerror(err));
}

}  // namespace hapticloc
