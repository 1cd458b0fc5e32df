#pragma once
// Atomic, durable writes: content goes to `PATH.tmp.<pid>`; close() flushes it to the disk (fsync),
// commit() renames it over PATH and fsyncs PATH's directory, so PATH holds the old content or the
// complete new one after a killed process and after a power cut, and two processes writing the same
// PATH never interleave (the last commit wins, complete). Every write is checked: a failure (disk
// full, EFBIG, EIO) throws OutputError and leaves nothing under PATH.
//
// Targets that are not regular files are never replaced by the rename: a character device or FIFO
// (/dev/null, /dev/stdout, a named pipe) is written directly (direct() is true; no temporary, no
// fsync), a symbolic link has its target replaced (the link stays), and a directory or socket is
// refused.
#include <fstream>
#include <string>

namespace hapticloc {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path, bool binary = false);  // throws OutputError if not writable
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();  // removes the temporary if commit() was not called

  std::ostream& stream() { return out_; }
  /// Flushes, closes and fsyncs the temporary, checking every write; the content is not yet under
  /// PATH. Lets a command with several outputs finish all of them before it renames any. Throws
  /// OutputError (the temporary is removed).
  void close();
  /// close() if needed, then renames into place and fsyncs PATH's directory. Throws OutputError
  /// naming the target on failure (the temporary is removed unless the rename already happened).
  void commit();
  /// True when writing straight into a device or FIFO (no temporary, nothing to rename).
  bool direct() const { return direct_; }
  const std::string& path() const { return path_; }
  /// Name of the temporary the content goes to until commit(); empty when direct().
  const std::string& temporary_path() const { return tmp_; }

 private:
  std::string path_;
  std::string tmp_;  // empty when direct
  std::ofstream out_;
  bool direct_ = false;
  bool closed_ = false;
  bool committed_ = false;
  int slot_ = -1;  // registration for removal on a fatal signal
};

/// Installs handlers for SIGINT, SIGTERM, SIGHUP and SIGPIPE that remove the temporaries of every
/// live AtomicFile, then die of the same signal (exit status 128 + signal to a shell). Idempotent.
void remove_temporaries_on_signals();

}  // namespace hapticloc
