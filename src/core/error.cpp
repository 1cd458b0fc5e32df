#include "hapticloc/core/error.hpp"

namespace hapticloc {

std::string format_input_error(const std::string& file, std::size_t line, const std::string& field,
                               const std::string& reason) {
  std::string msg = file.empty() ? std::string("<input>") : file;
  if (line > 0) {
    msg += ':';  // two appends: GCC 12 -O2 warns falsely on ":" + std::string (stringop-overflow)
    msg += std::to_string(line);
  }
  msg += ": ";
  if (!field.empty()) msg += "field '" + field + "': ";
  return msg + reason;
}

InputError::InputError(std::string file, std::size_t line, std::string field, const std::string& what)
    : std::runtime_error(format_input_error(file, line, field, what)),
      file_(std::move(file)),
      line_(line),
      field_(std::move(field)),
      reason_(what) {}

OutputError::OutputError(const std::string& path, const std::string& reason)
    : std::runtime_error((path.empty() ? std::string("<output>") : path) + ": " + reason), path_(path) {}

}  // namespace hapticloc
