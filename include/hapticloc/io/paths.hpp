#pragma once
// Checks of the paths a command is given, done before anything is read or written: an input must be
// a readable file (not a directory), and no output may name an input of the same command, whatever
// the spelling (links, `.`/`..`, hard links), so an input is never destroyed by its own command.
#include <string>
#include <vector>

namespace hapticloc {

/// A path and the option or role that named it, for messages ("--log", "the log's sidecar").
struct NamedPath {
  std::string role;
  std::string path;
};

/// Throws InputError naming `path` if it is missing, a directory, or cannot be opened for reading.
/// Devices and FIFOs (/dev/stdin, a named pipe) are accepted. "-" (standard input) is accepted.
void require_input_file(const std::string& path);

/// True if `a` and `b` name the same file: the same inode when both exist, else the same path after
/// resolving links and `.`/`..`.
bool same_file(const std::string& a, const std::string& b);

/// Throws ConfigError if an output names one of the inputs (a "-" on either side is never a file).
/// Inputs that do not exist are ignored.
void refuse_outputs_over_inputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

}  // namespace hapticloc
