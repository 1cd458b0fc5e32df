#include "hapticloc/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

namespace {

// Temporaries a fatal signal must remove. A handler may only call async-signal-safe functions:
// it reads these slots and calls unlink(2), nothing else.
constexpr int kSlots = 64;
std::atomic<char*> g_temporaries[kSlots];

int register_temporary(const std::string& tmp) {
  char* copy = ::strdup(tmp.c_str());
  if (!copy) return -1;
  for (int i = 0; i < kSlots; ++i) {
    char* expected = nullptr;
    if (g_temporaries[i].compare_exchange_strong(expected, copy)) return i;
  }
  std::free(copy);  // more than kSlots open at once: this one is only removed by the destructor
  return -1;
}

void unregister_temporary(int slot) {
  if (slot < 0) return;
  std::free(g_temporaries[slot].exchange(nullptr));
}

extern "C" void remove_temporaries_and_die(int sig) {
  for (auto& slot : g_temporaries)
    if (char* p = slot.load()) ::unlink(p);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

std::string errno_text(int err) { return err ? std::strerror(err) : "unknown error"; }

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

void remove_temporaries_on_signals() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) {
    struct sigaction sa {};
    sa.sa_handler = remove_temporaries_and_die;
    sigemptyset(&sa.sa_mask);
    ::sigaction(sig, &sa, nullptr);
  }
}

AtomicFile::AtomicFile(std::string path, bool binary) : path_(std::move(path)) {
  // Always binary on disk: text mode would only matter on platforms that rewrite '\n'.
  (void)binary;
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    // Replace the link's target, not the link: rename would turn the link into a regular file.
    std::error_code ec;
    const auto target = std::filesystem::canonical(path_, ec);
    if (ec) throw OutputError(path_, "is a symbolic link to a missing file (" + ec.message() + ")");
    path_ = target.string();
  }
  if (::stat(path_.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw OutputError(path_, "is a directory, expected a file name");
    if (S_ISSOCK(st.st_mode)) throw OutputError(path_, "is a socket, cannot write a file there");
    direct_ = S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode) || S_ISBLK(st.st_mode);
  }
  if (direct_) {
    out_.open(path_, std::ios::out | std::ios::binary);  // a device or FIFO: written in place
    if (!out_) {
      const int err = errno;
      throw OutputError(path_, "cannot write: " + errno_text(err));
    }
    return;
  }
  tmp_ = path_ + ".tmp." + std::to_string(::getpid());
  // Registered before it exists: a signal between creating and registering would leave it behind
  // (the handler's unlink of a name not yet created is harmless).
  slot_ = register_temporary(tmp_);
  out_.open(tmp_, std::ios::out | std::ios::trunc | std::ios::binary);
  if (!out_) {
    const int err = errno;
    unregister_temporary(slot_);
    slot_ = -1;
    throw OutputError(path_, "cannot write (temporary " + tmp_ + "): " + errno_text(err));
  }
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  if (out_.is_open()) out_.close();
  if (!tmp_.empty()) std::remove(tmp_.c_str());
  unregister_temporary(slot_);
}

void AtomicFile::close() {
  if (closed_) return;
  errno = 0;
  out_.flush();
  int err = errno;
  const bool flushed = static_cast<bool>(out_);
  out_.close();
  if (!err) err = errno;
  closed_ = true;
  if (!flushed || out_.fail()) {
    if (!tmp_.empty()) std::remove(tmp_.c_str());
    throw OutputError(path_, "write failed: " + errno_text(err) + "; nothing was written under this name");
  }
  if (direct_) return;  // a device or FIFO: nothing to make durable
  // The data reaches the disk before the name points at it: without this a power cut after the
  // rename can leave PATH naming an empty or partial file.
  if (const int sync_err = sync_path(tmp_, O_RDONLY, false); sync_err != 0) {
    std::remove(tmp_.c_str());
    throw OutputError(path_, "cannot flush the temporary file to disk: " + errno_text(sync_err) +
                                 "; nothing was written under this name");
  }
}

void AtomicFile::commit() {
  if (committed_) return;
  close();
  if (!tmp_.empty() && std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp_.c_str());
    throw OutputError(path_, "cannot rename the temporary file into place: " + errno_text(err));
  }
  committed_ = true;  // the temporary is gone: nothing left for the destructor
  unregister_temporary(slot_);
  if (direct_) return;
  // The rename is a change of the directory: sync it so the new name survives a power cut.
  const std::filesystem::path parent = std::filesystem::path(path_).parent_path();
  const std::string dir = parent.empty() ? std::string(".") : parent.string();
  if (const int err = sync_path(dir, O_RDONLY | O_DIRECTORY, true); err != 0)
    throw OutputError(path_, "cannot flush the directory " + dir + " to disk: " + errno_text(err));
}

}  // namespace hapticloc
