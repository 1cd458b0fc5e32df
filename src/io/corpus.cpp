#include "hapticloc/io/corpus.hpp"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <tuple>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/atomic_file.hpp"

namespace hapticloc {

namespace {

// Shortest representation that parses back to the same double (round-trip exact).
void append_number(std::string& out, double v) {
  char buf[32];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  (void)ec;  // 32 bytes always suffice for a double
  out.append(buf, p);
}

void append_number(std::string& out, long v) {
  char buf[24];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  (void)ec;
  out.append(buf, p);
}

// RFC 4180: quote a field only when it needs it.
void append_field(std::string& out, const std::string& s) {
  const bool needs = s.find_first_of(",\"\r\n") != std::string::npos ||
                     (!s.empty() && (s.front() == ' ' || s.back() == ' ' || s.front() == '\t' || s.back() == '\t'));
  if (!needs) {
    out += s;
    return;
  }
  out += '"';
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

}  // namespace

LogRow Corpus::row(std::size_t i) const {
  const auto r = static_cast<Eigen::Index>(i);
  LogRow out;
  out.scan = scan.at(i);
  out.swipe = swipe.at(i);
  out.t = t.at(i);
  out.hand = {hand(r, 0), hand(r, 1)};
  if (has_state()) out.state = Point2{state(r, 0), state(r, 1)};
  out.z = z.row(r).transpose();
  out.line = i < line.size() ? line[i] : 0;
  return out;
}

void Corpus::append(const LogRow& r) { append(std::vector<LogRow>{r}); }

void Corpus::append(const std::vector<LogRow>& rows) {
  if (rows.empty()) return;
  const std::size_t n = size();
  const bool with_state = n > 0 ? has_state() : rows.front().state.has_value();
  const auto m = static_cast<Eigen::Index>(channels.size());
  for (const auto& r : rows) {
    if (r.z.size() != m)
      throw ConfigError("Corpus::append: a row has " + std::to_string(r.z.size()) +
                        " measurement values but the corpus has " + std::to_string(m) + " channels");
    if (r.state.has_value() != with_state) throw ConfigError("Corpus::append: rows with and without state cannot be mixed");
  }
  const auto total = static_cast<Eigen::Index>(n + rows.size());
  hand.conservativeResize(total, 2);
  if (with_state) state.conservativeResize(total, 2);
  z.conservativeResize(total, m);
  auto i = static_cast<Eigen::Index>(n);
  for (const auto& r : rows) {
    hand(i, 0) = r.hand.x;
    hand(i, 1) = r.hand.y;
    if (with_state) {
      state(i, 0) = r.state->x;
      state(i, 1) = r.state->y;
    }
    z.row(i) = r.z.transpose();
    scan.push_back(r.scan);
    swipe.push_back(r.swipe);
    t.push_back(r.t);
    line.push_back(r.line);
    ++i;
  }
}

std::string sidecar_path(const std::string& data_path) { return data_path + ".json"; }

namespace {

LogReaderOptions reader_options(const CorpusReadOptions& options, const std::string& unit) {
  LogReaderOptions ro;
  ro.require_state = options.require_state;
  ro.state_needed_by = options.state_needed_by;
  ro.expected = options.expected;
  ro.required = options.required;
  ro.allow_nonfinite_measurements = options.allow_nonfinite_measurements;
  ro.inches_per_unit = inches_per_unit(unit);
  return ro;
}

// The CSV's unit and where it came from: an explicit override, the sidecar, or the default.
std::pair<std::string, std::string> resolve_unit(const CorpusReadOptions& o, bool has_sidecar, const Sidecar& sc) {
  if (!o.unit.empty()) return {o.unit, "--unit"};
  if (has_sidecar) return {sc.unit, "its sidecar"};
  return {o.default_unit, o.default_unit_origin};
}

Corpus read_rows(std::istream& in, const std::string& source, const CorpusReadOptions& options, Sidecar sidecar,
                 const std::string& unit, std::uintmax_t size) {
  (void)inches_per_unit(unit);  // ConfigError listing the valid units
  LogReader reader(in, source, reader_options(options, unit));

  // Collect columns first and build the matrices once: no per-row reallocation.
  const std::size_t m = reader.channels().size();
  std::vector<double> hand, state, z;
  Corpus c;
  c.source = source;
  c.channels = reader.channels();
  c.sidecar = std::move(sidecar);
  c.warnings = reader.warnings();
  LogRow row;
  while (reader.next(row)) {
    if (options.progress && size > 0 && (c.scan.size() & 4095) == 0) {
      const auto at = in.tellg();
      if (at >= 0) options.progress(static_cast<std::uintmax_t>(at), size);
    }
    c.scan.push_back(row.scan);
    c.swipe.push_back(row.swipe);
    c.t.push_back(row.t);
    c.line.push_back(row.line);
    hand.push_back(row.hand.x);
    hand.push_back(row.hand.y);
    if (row.state) {
      state.push_back(row.state->x);
      state.push_back(row.state->y);
    }
    z.insert(z.end(), row.z.data(), row.z.data() + m);
  }
  if (c.size() == 0) throw InputError(source, 1, "", "the file has a header but no data rows");
  const auto n = static_cast<Eigen::Index>(c.size());
  c.hand = Eigen::Map<const StateMatrix>(hand.data(), n, 2);
  if (!state.empty()) c.state = Eigen::Map<const StateMatrix>(state.data(), n, 2);
  c.z = Eigen::Map<const MeasurementMatrix>(z.data(), n, static_cast<Eigen::Index>(m));
  if (options.progress && size > 0) options.progress(size, size);
  return c;
}

}  // namespace

Corpus read_corpus(std::istream& in, const std::string& source, CorpusReadOptions options, Sidecar sidecar) {
  const std::string unit = options.unit.empty() ? sidecar.unit : options.unit;
  return read_rows(in, source, options, std::move(sidecar), unit, 0);
}

OpenLog open_log(const std::string& path, const CorpusReadOptions& options) {
  OpenLog log;
  log.path = path;
  bool has_sidecar = false;
  if (path != "-") {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "", "is a directory, expected a CSV file");
    auto file = std::make_unique<std::ifstream>(path, std::ios::binary);
    if (!*file) throw InputError(path, 0, "", "cannot open the file");
    if (std::filesystem::is_regular_file(path, ec)) log.size = std::filesystem::file_size(path, ec);
    if (ec) log.size = 0;
    log.file = std::move(file);
    const std::string side = sidecar_path(path);
    if (std::filesystem::exists(side, ec)) {
      log.sidecar = read_sidecar(side, &log.warnings);
      has_sidecar = true;
    }
  }
  std::tie(log.unit, log.unit_origin) = resolve_unit(options, has_sidecar, log.sidecar);
  (void)inches_per_unit(log.unit);
  log.reader = std::make_unique<LogReader>(log.file ? *log.file : std::cin, path, reader_options(options, log.unit));
  for (const auto& w : log.reader->warnings()) log.warnings.push_back(w);
  return log;
}

Corpus read_corpus(const std::string& path, CorpusReadOptions options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "", "is a directory, expected a CSV file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open the file");
  std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) size = 0;
  const std::string side = sidecar_path(path);
  std::vector<std::string> warnings;
  const bool has_sidecar = std::filesystem::exists(side, ec);
  Sidecar sc = has_sidecar ? read_sidecar(side, &warnings) : Sidecar{};
  const auto [unit, origin] = resolve_unit(options, has_sidecar, sc);
  Corpus c = read_rows(in, path, options, std::move(sc), unit, size);
  c.unit_origin = origin;
  c.sidecar.unit = unit;
  warnings.insert(warnings.end(), c.warnings.begin(), c.warnings.end());
  c.warnings = std::move(warnings);
  return c;
}

void write_corpus(const std::string& path, const Corpus& corpus) {
  const std::size_t n = corpus.size();
  const auto rows = static_cast<Eigen::Index>(n);
  const std::size_t m = corpus.channels.size();
  const bool with_state = corpus.has_state();
  if (corpus.scan.size() != n || corpus.swipe.size() != n || corpus.hand.rows() != rows || corpus.hand.cols() != 2 ||
      corpus.z.rows() != rows || static_cast<std::size_t>(corpus.z.cols()) != m ||
      (corpus.state.rows() != 0 && !with_state))
    throw ConfigError("write_corpus(" + path + "): the corpus columns have inconsistent sizes");
  for (const auto& name : corpus.channels.names())
    if (!ChannelLayout::is_measurement_column(name))  // it would be ignored when read back
      throw ConfigError("write_corpus(" + path + "): channel '" + name + "' is not named prop.<name> or tact.<sensor>.<k>");

  AtomicFile f(path);
  std::string out = "scan,swipe,t,hand_x,hand_y";
  if (with_state) out += ",x,y";
  for (const auto& name : corpus.channels.names()) {
    out += ',';
    append_field(out, name);
  }
  out += '\n';
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    append_number(out, corpus.scan[i]);
    out += ',';
    append_number(out, corpus.swipe[i]);
    out += ',';
    append_number(out, corpus.t[i]);
    for (int k = 0; k < 2; ++k) {
      out += ',';
      append_number(out, corpus.hand(r, k));
    }
    if (with_state)
      for (int k = 0; k < 2; ++k) {
        out += ',';
        append_number(out, corpus.state(r, k));
      }
    for (std::size_t k = 0; k < m; ++k) {
      out += ',';
      append_number(out, corpus.z(r, static_cast<Eigen::Index>(k)));
    }
    out += '\n';
    if (out.size() > (1u << 16)) {  // flush in blocks to bound memory
      f.stream() << out;
      out.clear();
    }
  }
  f.stream() << out;
  f.commit();
  write_sidecar(sidecar_path(path), corpus.sidecar);
}

}  // namespace hapticloc
