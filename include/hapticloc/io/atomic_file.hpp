#pragma once
// Atomic, durable writes: content goes to `PATH.tmp.<pid>`; commit() flushes it to the disk (fsync),
// renames it over PATH and fsyncs PATH's directory, so PATH holds the old content or the complete
// new one after a killed process and after a power cut.
#include <fstream>
#include <string>

namespace hapticloc {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path, bool binary = false);  // throws InputError if not writable
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();  // removes the temporary if commit() was not called

  std::ostream& stream() { return out_; }
  /// flush, close, fsync the temporary, rename it over the target, fsync the target's directory.
  /// Throws InputError naming the target on any failure (the temporary is removed unless the rename
  /// already happened).
  void commit();
  /// Name of the temporary the content goes to until commit().
  const std::string& temporary_path() const { return tmp_; }

 private:
  std::string path_;
  std::string tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace hapticloc
