#include "hapticloc/map/map_file.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/sidecar.hpp"

namespace hapticloc {

namespace {

constexpr char kMagic[8] = {'H', 'A', 'P', 'T', 'M', 'A', 'P', '\0'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 8;  // magic, version, payload size
constexpr std::size_t kTrailerBytes = 8;         // checksum

template <class T>
T to_little(T v) {
  static_assert(std::is_integral_v<T>);
  if constexpr (std::endian::native == std::endian::big) {
    T r{};
    for (std::size_t i = 0; i < sizeof(T); ++i) r = static_cast<T>((r << 8) | ((v >> (8 * i)) & 0xff));
    return r;
  }
  return v;
}

// Little-endian byte sink.
class Writer {
 public:
  void u32(std::uint32_t v) { raw(to_little(v)); }
  void u64(std::uint64_t v) { raw(to_little(v)); }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void str(const std::string& s) {
    u64(s.size());
    bytes_.append(s);
  }
  void f64s(const double* p, std::size_t n) {
    if constexpr (std::endian::native == std::endian::little) {
      bytes_.append(reinterpret_cast<const char*>(p), n * sizeof(double));
    } else {
      for (std::size_t i = 0; i < n; ++i) f64(p[i]);
    }
  }
  std::string& bytes() { return bytes_; }

 private:
  template <class T>
  void raw(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    bytes_.append(b, sizeof(T));
  }
  std::string bytes_;
};

// Bounds-checked little-endian reader of the payload straight from the file into its destination
// (no whole-file buffer: a 25k x 19 map loads in milliseconds). Every size is checked against the
// bytes that remain before anything is allocated. The checksum was verified in an earlier pass.
class Reader {
 public:
  Reader(std::istream& in, std::size_t n, const std::string& file) : in_(in), remaining_(n), file_(file) {}

  std::size_t remaining() const { return remaining_; }
  [[noreturn]] void corrupt(const std::string& what) const {
    throw InputError(file_, 0, "", "corrupt map file (inconsistent payload): " + what);
  }
  void need(std::size_t n, const char* what) const {
    if (n > remaining_)
      corrupt(std::string(what) + " needs " + std::to_string(n) + " bytes, only " + std::to_string(remaining_) + " left");
  }
  std::uint64_t u64(const char* what) {
    std::uint64_t v;
    bytes(&v, sizeof v, what);
    return to_little(v);
  }
  std::int64_t i64(const char* what) { return static_cast<std::int64_t>(u64(what)); }
  std::string str(const char* what) {
    const std::uint64_t n = u64(what);
    need(n, what);
    std::string s(static_cast<std::size_t>(n), '\0');
    bytes(s.data(), s.size(), what);
    return s;
  }
  void f64s(double* dst, std::size_t n, const char* what) {
    bytes(dst, n * sizeof(double), what);  // callers guarantee n * 8 does not overflow
    if constexpr (std::endian::native == std::endian::big)
      for (std::size_t i = 0; i < n; ++i) dst[i] = std::bit_cast<double>(to_little(std::bit_cast<std::uint64_t>(dst[i])));
  }

 private:
  void bytes(void* dst, std::size_t n, const char* what) {
    need(n, what);
    if (n > 0 && !in_.read(static_cast<char*>(dst), static_cast<std::streamsize>(n)))
      throw InputError(file_, 0, "", "cannot read the map file");
    remaining_ -= n;
  }
  std::istream& in_;
  std::size_t remaining_;
  const std::string& file_;
};

std::uint64_t read_u64_le(const char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return to_little(v);
}

bool looks_like_text(const std::string& bytes) {
  const std::size_t n = std::min<std::size_t>(bytes.size(), 64);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(bytes[i]);
    if (c < 0x09 || (c > 0x0d && c < 0x20)) return false;
  }
  return n > 0;
}

}  // namespace

std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t seed) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint64_t h = seed;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

void save_map(const HapticMap& map, const std::string& path) {
  const std::size_t n = map.size();
  const std::size_t m = map.channels().size();
  Writer w;
  w.u64(map.config().k);
  w.u64(m);
  for (const auto& name : map.channels().names()) w.str(name);
  nlohmann::json meta = sidecar_to_json(sidecar_of(map.meta()));
  meta["data_unit"] = map.meta().unit;  // the corpus CSV's unit: the default unit of the logs read against the map
  w.str(meta.dump());
  w.str(map.source());
  // Version 2: the fitted parameters as JSON text ("" = none).
  w.str(map.config().fitted ? fitted_to_json(*map.config().fitted).dump() : std::string());
  w.u64(n);
  w.f64s(map.states().data(), n * 2);
  w.f64s(map.measurements().data(), n * m);
  for (std::size_t i = 0; i < n; ++i) w.i64(i < map.swipe_ids().size() ? map.swipe_ids()[i] : 0);
  const std::string& payload = w.bytes();

  Writer head;
  head.bytes().append(kMagic, sizeof kMagic);
  head.u32(kMapFormatVersion);
  head.u64(payload.size());
  Writer tail;
  tail.u64(fnv1a64(payload.data(), payload.size()));

  AtomicFile f(path, true);
  f.stream().write(head.bytes().data(), static_cast<std::streamsize>(head.bytes().size()));
  f.stream().write(payload.data(), static_cast<std::streamsize>(payload.size()));
  f.stream().write(tail.bytes().data(), static_cast<std::streamsize>(tail.bytes().size()));
  f.commit();
}

std::shared_ptr<const HapticMap> load_map(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "", "is a directory, expected a map file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(path, 0, "", "cannot open the map file");
  const std::streamoff end = in.tellg();
  if (end < 0) throw InputError(path, 0, "", "cannot read the map file");
  const auto size = static_cast<std::size_t>(end);
  in.seekg(0);
  std::string head(std::min<std::size_t>(size, 64), '\0');
  if (!in.read(head.data(), static_cast<std::streamsize>(head.size())))
    throw InputError(path, 0, "", "cannot read the map file");

  if (size == 0) throw InputError(path, 0, "", "empty file, not a hapticloc map file");
  if (std::memcmp(head.data(), kMagic, std::min(size, sizeof kMagic)) != 0)
    throw InputError(path, 0, "", std::string("not a hapticloc map file (wrong magic bytes") +
                                      (looks_like_text(head) ? "; it looks like a text file, e.g. a CSV corpus" : "") +
                                      ")");
  if (size < kHeaderBytes + kTrailerBytes)
    throw InputError(path, 0, "", "truncated: expected at least " + std::to_string(kHeaderBytes + kTrailerBytes) +
                                      " bytes, got " + std::to_string(size));
  std::uint32_t version;
  std::memcpy(&version, head.data() + 8, 4);
  version = to_little(version);
  if (version > kMapFormatVersion)
    throw InputError(path, 0, "", "written by a newer hapticloc, format version " + std::to_string(version) +
                                      "; this build reads <=" + std::to_string(kMapFormatVersion));
  if (version == 0) throw InputError(path, 0, "", "invalid format version 0");
  const std::uint64_t payload_size = read_u64_le(head.data() + 12);
  if (payload_size > size - kHeaderBytes - kTrailerBytes)
    throw InputError(path, 0, "", "truncated: expected " + std::to_string(kHeaderBytes) + " + " +
                                      std::to_string(payload_size) + " + " + std::to_string(kTrailerBytes) +
                                      " bytes (header, payload, checksum), got " + std::to_string(size));
  const std::size_t expected = static_cast<std::size_t>(payload_size) + kHeaderBytes + kTrailerBytes;
  if (size != expected)
    throw InputError(path, 0, "", "corrupt: expected " + std::to_string(expected) + " bytes, got " +
                                      std::to_string(size) + " (trailing data)");

  // Pass 1: checksum in blocks, so that nothing inside an unverified payload is trusted.
  {
    in.seekg(static_cast<std::streamoff>(kHeaderBytes));
    std::vector<char> block(std::size_t{1} << 16);
    std::uint64_t h = fnv1a64(nullptr, 0);
    for (std::size_t left = static_cast<std::size_t>(payload_size); left > 0;) {
      const std::size_t n = std::min(left, block.size());
      if (!in.read(block.data(), static_cast<std::streamsize>(n))) throw InputError(path, 0, "", "cannot read the map file");
      h = fnv1a64(block.data(), n, h);
      left -= n;
    }
    char sum[8];
    if (!in.read(sum, 8)) throw InputError(path, 0, "", "cannot read the map file");
    if (h != read_u64_le(sum)) throw InputError(path, 0, "", "corrupt (checksum mismatch)");
  }

  // Pass 2: parse.
  in.seekg(static_cast<std::streamoff>(kHeaderBytes));
  Reader r(in, static_cast<std::size_t>(payload_size), path);
  MapConfig config;
  config.k = static_cast<std::size_t>(r.u64("k"));
  const std::uint64_t m = r.u64("channel count");
  if (m > r.remaining() / 8) r.corrupt("channel count " + std::to_string(m) + " does not fit in the file");
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(m));
  for (std::uint64_t i = 0; i < m; ++i) names.push_back(r.str("channel name"));
  const std::string sidecar_text = r.str("sidecar");
  const std::string source = r.str("source name");
  if (version >= 2) {
    const std::string fitted = r.str("fitted parameters");
    if (!fitted.empty()) {
      try {
        config.fitted = fitted_from_json(nlohmann::json::parse(fitted));
      } catch (const std::exception& e) {
        r.corrupt(std::string("fitted parameters: ") + e.what());
      }
    }
  }
  const std::uint64_t n = r.u64("row count");
  // Each row holds 2 states, m measurements and a swipe id, 8 bytes each.
  if (n > r.remaining() / 8 / (3 + m)) r.corrupt("row count " + std::to_string(n) + " does not fit in the file");
  if (n * 8 * (3 + m) != r.remaining())
    r.corrupt(std::to_string(r.remaining()) + " bytes of rows, expected " + std::to_string(n * 8 * (3 + m)));

  const auto rows = static_cast<Eigen::Index>(n);
  StateMatrix states(rows, 2);
  MeasurementMatrix z(rows, static_cast<Eigen::Index>(m));
  std::vector<long> ids(static_cast<std::size_t>(n));
  r.f64s(states.data(), static_cast<std::size_t>(n * 2), "states");
  r.f64s(z.data(), static_cast<std::size_t>(n * m), "measurements");
  for (auto& id : ids) id = static_cast<long>(r.i64("swipe id"));

  for (const auto& name : names) {
    // Only names a corpus could have given: a CSV reader would never produce "x", "" or a NUL byte.
    bool printable = true;
    for (const unsigned char c : name) printable = printable && c >= 0x20 && c != 0x7f;
    if (!ChannelLayout::is_measurement_column(name) || !printable || name.size() > 256)
      r.corrupt("channel name " + nlohmann::json(name).dump(-1, ' ', true, nlohmann::json::error_handler_t::replace) +
                " is not a prop.* or tact.* channel");
  }
  if (m > limits::kMaxChannels)
    r.corrupt(std::to_string(m) + " channels: more than the limit of " + std::to_string(limits::kMaxChannels));
  ChannelLayout channels;
  try {
    channels = ChannelLayout(std::move(names));
  } catch (const ConfigError& e) {
    r.corrupt(e.what());
  }
  MaterialInfo meta;
  try {
    const std::string where = path + " (embedded sidecar)";
    nlohmann::json j;
    try {
      j = parse_json(sidecar_text, where);
    } catch (const InputError& e) {
      r.corrupt("embedded sidecar: " + e.reason());
    }
    std::string data_unit = "inch";
    if (j.is_object() && j.contains("data_unit")) {
      if (!j["data_unit"].is_string()) r.corrupt("embedded sidecar: 'data_unit' is not a string");
      data_unit = j["data_unit"].get<std::string>();
      j.erase("data_unit");
      try {
        (void)inches_per_unit(data_unit);
      } catch (const ConfigError& e) {
        r.corrupt(std::string("embedded sidecar: 'data_unit': ") + e.what());
      }
    }
    meta = material_info(sidecar_from_json(j, where));
    meta.unit = data_unit;
  } catch (const nlohmann::json::exception& e) {
    r.corrupt(std::string("embedded sidecar: ") + e.what());
  }

  // The same checks as HapticMap::build, so a hand-edited file cannot yield an unusable map.
  if (n == 0) r.corrupt("the map has no rows");
  if (m == 0) r.corrupt("the map has no measurement channels");
  if (config.k == 0 || config.k > n)
    r.corrupt("k = " + std::to_string(config.k) + " is not in [1, " + std::to_string(n) + "]");
  if (!states.allFinite()) r.corrupt("non-finite state");
  if (states.cwiseAbs().maxCoeff() > limits::kMaxCoordinate) r.corrupt("a state beyond the limit of 1e6 inches");
  if (!z.allFinite()) r.corrupt("non-finite measurement");
  const Box2 box = bounding_box(states);
  if (box.width() <= 0.0 && box.height() <= 0.0) r.corrupt("all states are identical");

  return std::make_shared<const HapticMap>(std::move(states), std::move(z), std::move(channels), std::move(meta), config,
                                           source, std::move(ids));
}

}  // namespace hapticloc
