#pragma once
// Atomic writes: content goes to `PATH.tmp.<pid>` and is renamed over PATH on commit(), so a killed
// process never leaves a half-written file under the final name.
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
  void commit();  // flush, close, rename; throws InputError on failure

 private:
  std::string path_;
  std::string tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace hapticloc
