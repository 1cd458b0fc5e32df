#pragma once
// Errors about user input: every one names where it happened (file, line, field) so that a user can
// fix the file. The CLI turns them into a message on stderr and a non-zero exit.
#include <cstddef>
#include <stdexcept>
#include <string>

namespace hapticloc {

class InputError : public std::runtime_error {
 public:
  /// `line` is 1-based; 0 means "not about one line" (a whole file, a config value).
  /// `field` is a column or JSON key; empty when not about one field.
  InputError(std::string file, std::size_t line, std::string field, const std::string& what);

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  const std::string& field() const { return field_; }
  /// The message without the location prefix.
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  std::size_t line_;
  std::string field_;
  std::string reason_;
};

/// A data file that ends in the middle of a line (its writer was killed): the rows before it are
/// complete. Callers that stream a live log may stop there instead of failing.
class TruncatedLineError : public InputError {
 public:
  using InputError::InputError;
};

/// Message format: "FILE:LINE: field 'FIELD': REASON" (parts omitted when absent).
std::string format_input_error(const std::string& file, std::size_t line, const std::string& field,
                               const std::string& reason);

/// A configuration or usage error that is not tied to a file (bad model name, k too large, ...).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output could not be written (disk full, no permission, a directory in the way). Nothing is left
/// under the output's final name. The CLI exits with status 3.
class OutputError : public std::runtime_error {
 public:
  OutputError(const std::string& path, const std::string& reason);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace hapticloc
