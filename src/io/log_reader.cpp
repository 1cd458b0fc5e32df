#include "hapticloc/io/log_reader.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <string_view>
#include <unordered_map>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"

namespace hapticloc {

namespace {

constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;  // 1 MiB: far above any real row, bounds memory

enum class LineStatus { kEof, kNewline, kNoNewline };

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool is_blank(const std::string& s) { return trim(s).empty(); }

// Shortened copy of a field for messages, so a 1 MiB field does not become a 1 MiB message.
std::string quote_value(std::string_view s) {
  constexpr std::size_t kMax = 40;
  if (s.size() <= kMax) return "'" + std::string(s) + "'";
  return "'" + std::string(s.substr(0, kMax)) + "...'";
}

enum class NumStatus { kOk, kEmpty, kBad, kNonFinite, kRange };

// Locale-independent; the whole field (minus surrounding blanks) must be consumed.
NumStatus parse_double(std::string_view s, double& out) {
  s = trim(s);
  if (s.empty()) return NumStatus::kEmpty;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') {
    ++b;
    if (b == e || *b == '-' || *b == '+') return NumStatus::kBad;
  }
  const auto [p, ec] = std::from_chars(b, e, out, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) return NumStatus::kRange;
  if (ec != std::errc() || p != e) return NumStatus::kBad;
  if (!std::isfinite(out)) return NumStatus::kNonFinite;
  return NumStatus::kOk;
}

std::string number_problem(NumStatus st, std::string_view value) {
  switch (st) {
    case NumStatus::kEmpty: return "expected a number, got an empty field";
    case NumStatus::kNonFinite: return "expected a finite number, got " + quote_value(trim(value));
    case NumStatus::kRange: return "number out of range: " + quote_value(trim(value));
    default: return "expected a number, got " + quote_value(trim(value));
  }
}

}  // namespace

bool split_csv_line(const std::string& line, std::vector<std::string>& fields, std::string* problem) {
  // Fields are reused (not reallocated) across calls: the reader calls this once per row.
  std::size_t n = 0;
  std::size_t i = 0;
  const std::size_t size = line.size();
  for (;;) {
    if (n == fields.size()) fields.emplace_back();
    std::string& f = fields[n++];
    f.clear();
    if (i < size && line[i] == '"') {
      ++i;
      for (;;) {
        if (i >= size) {
          fields.resize(n);  // the last field is the one whose quote is open
          if (problem) *problem = "unterminated quote";
          return false;
        }
        const char c = line[i++];
        if (c != '"') {
          f += c;
        } else if (i < size && line[i] == '"') {
          f += '"';  // "" inside quotes is a literal quote
          ++i;
        } else {
          break;
        }
      }
      // Blanks may pad a quoted field; anything else after the closing quote ("0.5"7 would read as
      // 0.57) is an error.
      while (i < size && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i < size && line[i] != ',') {
        fields.resize(n);
        if (problem) *problem = "text after the closing quote of a quoted field";
        return false;
      }
    } else {
      const std::size_t comma = line.find(',', i);
      const std::size_t end = comma == std::string::npos ? size : comma;
      f.append(line, i, end - i);
      i = end;
    }
    if (i >= size) break;
    ++i;  // the comma
  }
  fields.resize(n);
  return true;
}

namespace {

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

}  // namespace

std::string likely_column(const std::string& column, const ChannelLayout* expected) {
  const std::string low = lowercase(column);
  for (const char* r : {"scan", "swipe", "t", "hand_x", "hand_y", "x", "y"})
    if (low == r && column != r) return r;
  if (expected)
    for (const auto& name : expected->names())
      if (lowercase(name) == low && name != column) return name;
  // A prop/tact prefix with another separator or case: "prop_gap", "Prop.gap", "tact-index-3".
  std::string candidate;
  for (const char* prefix : {"prop", "tact"}) {
    if (low.rfind(prefix, 0) != 0 || low.size() < 6) continue;
    const char sep = low[4];
    if (sep != '.' && sep != '_' && sep != '-' && sep != ' ') continue;
    candidate = std::string(prefix) + "." + column.substr(5);
    if (candidate[0] == 't') {  // tact.<sensor>.<k>: the separator before a trailing index becomes a dot
      std::size_t k = candidate.size();
      while (k > 5 && candidate[k - 1] >= '0' && candidate[k - 1] <= '9') --k;
      if (k < candidate.size() && k > 6 && (candidate[k - 1] == '_' || candidate[k - 1] == '-' || candidate[k - 1] == ' '))
        candidate[k - 1] = '.';
    }
  }
  if (candidate.empty() || candidate == column) return "";
  if (expected)
    for (const auto& name : expected->names())
      if (lowercase(name) == lowercase(candidate)) return name;
  return candidate;
}

namespace {

// One physical line without its terminator ("\n" or "\r\n"). Reads character by character from the
// stream buffer, which returns as soon as a line is available: a live pipe is never waited on for more.
LineStatus read_line(std::istream& in, std::string& buf, const std::string& source, std::size_t line_no) {
  buf.clear();
  std::streambuf* sb = in.rdbuf();
  if (sb == nullptr) return LineStatus::kEof;
  for (;;) {
    const int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      if (!buf.empty() && buf.back() == '\r') buf.pop_back();
      in.setstate(std::ios::eofbit);
      return buf.empty() ? LineStatus::kEof : LineStatus::kNoNewline;
    }
    if (c == '\n') {
      if (!buf.empty() && buf.back() == '\r') buf.pop_back();
      return LineStatus::kNewline;
    }
    buf.push_back(static_cast<char>(c));
    if (buf.size() > kMaxLineBytes)
      throw InputError(source, line_no, "", "line longer than 1 MiB (" + std::to_string(kMaxLineBytes) +
                                                " bytes); is this a CSV file?");
  }
}

}  // namespace

LogReader::LogReader(std::istream& in, std::string source, LogReaderOptions options)
    : in_(in), source_(std::move(source)), options_(std::move(options)) {
  if (!(options_.inches_per_unit > 0.0) || !std::isfinite(options_.inches_per_unit))
    throw ConfigError("inches_per_unit must be a positive finite number");

  // The header is the first non-blank line.
  LineStatus st;
  do {
    st = read_line(in_, buf_, source_, line_ + 1);
    if (st == LineStatus::kEof) throw InputError(source_, line_ + 1, "", "empty file: expected a header row");
    ++line_;
  } while (is_blank(buf_));
  if (line_ == 1 && buf_.rfind("\xEF\xBB\xBF", 0) == 0) buf_.erase(0, 3);  // UTF-8 byte order mark
  std::string problem;
  if (!split_csv_line(buf_, header_, &problem))
    throw InputError(source_, line_, "", problem + " in the header (column " + std::to_string(header_.size()) + ")");
  for (auto& h : header_) h = std::string(trim(h));

  // Only columns we use must be unique; duplicated unknown columns are ignored like any unknown column.
  const char* const kRequired[] = {"scan", "swipe", "t", "hand_x", "hand_y"};
  auto is_used = [&](const std::string& name) {
    for (const char* r : kRequired)
      if (name == r) return true;
    return name == "x" || name == "y" || ChannelLayout::is_measurement_column(name);
  };
  std::unordered_map<std::string, int> col;
  for (std::size_t c = 0; c < header_.size(); ++c) {
    const std::string& name = header_[c];
    if (!is_used(name)) continue;
    const auto [it, fresh] = col.emplace(name, static_cast<int>(c));
    if (!fresh)
      throw InputError(source_, line_, name,
                       "duplicated column (columns " + std::to_string(it->second + 1) + " and " + std::to_string(c + 1) + ")");
  }
  auto find = [&](const std::string& name) {
    const auto it = col.find(name);
    return it == col.end() ? -1 : it->second;
  };

  std::vector<std::string> missing;
  for (const char* r : kRequired)
    if (find(r) < 0) missing.emplace_back(r);
  col_x_ = find("x");
  col_y_ = find("y");
  if (options_.require_state) {
    if (col_x_ < 0) missing.emplace_back("x");
    if (col_y_ < 0) missing.emplace_back("y");
  }
  if (!missing.empty()) {
    std::string reason = "missing required column";
    if (missing.size() > 1) {
      reason += " (all missing:";
      for (const auto& m : missing) reason += " '" + m + "'";
      reason += ")";
    }
    if (options_.require_state && (missing.back() == "x" || missing.back() == "y"))
      reason += "; " + options_.state_needed_by + " needs the state columns 'x' and 'y'";
    throw InputError(source_, line_, missing.front(), reason);
  }
  if ((col_x_ < 0) != (col_y_ < 0)) {
    const bool has_x = col_x_ >= 0;
    throw InputError(source_, line_, has_x ? "y" : "x",
                     std::string("missing column: '") + (has_x ? "x" : "y") + "' is present and the state needs both");
  }
  col_scan_ = find("scan");
  col_swipe_ = find("swipe");
  col_t_ = find("t");
  col_hx_ = find("hand_x");
  col_hy_ = find("hand_y");

  const ChannelLayout* expected = options_.expected ? &*options_.expected : nullptr;
  std::size_t near_misses = 0;
  for (const auto& name : header_) {
    if (is_used(name)) continue;
    const std::string meant = likely_column(name, expected);
    if (meant.empty()) continue;
    if (++near_misses <= 10)  // a header of thousands of them must not become thousands of lines
      warnings_.push_back(format_input_error(source_, line_, name, "unknown column, ignored; did you mean '" + meant + "'?"));
  }
  if (near_misses > 10)
    warnings_.push_back(format_input_error(source_, line_, "", std::to_string(near_misses - 10) +
                                                                  " more unknown columns that look like channels, ignored"));

  if (options_.expected) {
    channels_ = *options_.expected;
    std::vector<bool> needed(channels_.size(), options_.required.empty());
    for (const std::size_t i : options_.required)
      if (i < needed.size()) needed[i] = true;
    std::vector<std::string> absent;
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      const std::string& name = channels_.names()[i];
      const int c = needed[i] ? find(name) : -1;
      if (needed[i] && c < 0) absent.push_back(name);
      channel_columns_.push_back(c);
    }
    if (!absent.empty()) {
      std::string reason = "channel needed by the expected layout is missing (" + std::to_string(absent.size()) +
                           " of " + std::to_string(channels_.size()) + " missing:";
      for (const auto& a : absent) reason += " " + a;
      throw InputError(source_, line_, absent.front(), reason + ")");
    }
  } else {
    std::vector<std::string> names;
    for (std::size_t c = 0; c < header_.size(); ++c)
      if (ChannelLayout::is_measurement_column(header_[c])) {
        names.push_back(header_[c]);
        channel_columns_.push_back(static_cast<int>(c));
      }
    if (names.size() > limits::kMaxChannels)
      throw InputError(source_, line_, names[limits::kMaxChannels],
                       std::to_string(names.size()) + " measurement channels: more than the limit of " +
                           std::to_string(limits::kMaxChannels));
    channels_ = ChannelLayout(std::move(names));  // unique: duplicates were rejected above
  }
}

bool LogReader::next(LogRow& row) {
  LineStatus st;
  do {
    st = read_line(in_, buf_, source_, line_ + 1);
    if (st == LineStatus::kEof) {
      if (in_.bad()) throw InputError(source_, line_ + 1, "", "read error");
      return false;
    }
    ++line_;
  } while (is_blank(buf_));  // blank lines (e.g. a trailing one) carry no data

  std::string problem;
  if (!split_csv_line(buf_, fields_, &problem)) {
    const std::size_t c = fields_.size() - 1;
    throw InputError(source_, line_, c < header_.size() ? header_[c] : "", problem);
  }
  if (fields_.size() != header_.size()) {
    const std::string counts =
        "expected " + std::to_string(header_.size()) + " fields, got " + std::to_string(fields_.size());
    if (st == LineStatus::kNoNewline && fields_.size() < header_.size())
      throw TruncatedLineError(source_, line_, "", "truncated line: " + counts + " (the last line has no newline)");
    throw InputError(source_, line_, "", "wrong number of fields: " + counts);
  }

  auto field_name = [&](int c) -> const std::string& { return header_[static_cast<std::size_t>(c)]; };
  auto required = [&](int c) {
    double v = 0.0;
    const NumStatus s = parse_double(fields_[static_cast<std::size_t>(c)], v);
    if (s != NumStatus::kOk)
      throw InputError(source_, line_, field_name(c), number_problem(s, fields_[static_cast<std::size_t>(c)]));
    return v;
  };
  auto integer = [&](int c) {
    const std::string_view f = trim(fields_[static_cast<std::size_t>(c)]);
    long v = 0;
    const auto [p, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    auto bounded = [&](long id) {
      if (id > limits::kMaxScanOrSwipe || id < -limits::kMaxScanOrSwipe)
        throw InputError(source_, line_, field_name(c), "id out of range: " + quote_value(f) + " (limit +-1e9)");
      return id;
    };
    if (ec == std::errc() && p == f.data() + f.size() && !f.empty()) return bounded(v);
    // Tools such as pandas write integer columns as "3.0"; an integral decimal is accepted.
    double d = 0.0;
    if (parse_double(f, d) == NumStatus::kOk && d == std::floor(d) && std::fabs(d) < 9.0e15)
      return bounded(static_cast<long>(d));
    if (ec == std::errc::result_out_of_range)
      throw InputError(source_, line_, field_name(c), "id out of range: " + quote_value(f) + " (limit +-1e9)");
    throw InputError(source_, line_, field_name(c),
                     f.empty() ? std::string("expected an integer, got an empty field")
                               : "expected an integer, got " + quote_value(f));
  };

  row.scan = integer(col_scan_);
  row.swipe = integer(col_swipe_);
  row.t = required(col_t_);
  auto length = [&](int c) {
    const double raw = required(c);
    const double v = options_.inches_per_unit * raw;
    if (!std::isfinite(v)) throw InputError(source_, line_, field_name(c), "number out of range after unit conversion");
    if (std::fabs(v) > limits::kMaxCoordinate)
      throw InputError(source_, line_, field_name(c),
                       "length out of range: " + quote_value(trim(fields_[static_cast<std::size_t>(c)])) +
                           " is beyond the limit of 1e6 inches");
    return v;
  };
  row.hand = {length(col_hx_), length(col_hy_)};
  if (col_x_ >= 0)
    row.state = Point2{length(col_x_), length(col_y_)};
  else
    row.state.reset();
  row.z.resize(static_cast<Eigen::Index>(channel_columns_.size()));
  for (std::size_t k = 0; k < channel_columns_.size(); ++k) {
    const int c = channel_columns_[k];
    if (c < 0) {  // an expected channel the caller does not read
      row.z[static_cast<Eigen::Index>(k)] = 0.0;
      continue;
    }
    const std::string& f = fields_[static_cast<std::size_t>(c)];
    double v = 0.0;
    const NumStatus ns = parse_double(f, v);
    if (ns != NumStatus::kOk) {
      // A missing or non-finite reading is the caller's to skip if it asked for that.
      const bool missing_value = ns == NumStatus::kNonFinite || ns == NumStatus::kEmpty;
      if (!(missing_value && options_.allow_nonfinite_measurements))
        throw InputError(source_, line_, field_name(c), number_problem(ns, f));
      v = std::numeric_limits<double>::quiet_NaN();
    }
    row.z[static_cast<Eigen::Index>(k)] = v;
  }
  row.line = line_;
  return true;
}

}  // namespace hapticloc
