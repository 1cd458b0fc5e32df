// Fuzzes the map-file loader: any bytes give a map or an InputError, never a crash or a huge allocation.
// Each input is tried twice: as is (header, version, checksum checks) and with a valid header and
// checksum stamped around it, so the fuzzer also reaches the payload parser behind the checksum gate.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>

#include "hapticloc/core/error.hpp"
#include "hapticloc/map/map_file.hpp"

namespace {

void try_load(const std::string& path, const std::string& bytes) {
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  try {
    const auto map = hapticloc::load_map(path);
    if (!map || map->size() == 0) __builtin_trap();
  } catch (const hapticloc::InputError&) {
  } catch (const hapticloc::ConfigError&) {
  }
}

void put_le(std::string& s, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/hapticloc_fuzz_map_" + std::to_string(::getpid()) + ".hlmap";
  const std::string raw(reinterpret_cast<const char*>(data), size);
  try_load(path, raw);
  // Payload = the input without what looks like a header and a checksum (seeds are whole map files).
  const std::string payload = size >= 28 && std::memcmp(data, "HAPTMAP", 7) == 0 ? raw.substr(20, size - 28) : raw;
  std::string stamped("HAPTMAP\0", 8);
  put_le(stamped, hapticloc::kMapFormatVersion, 4);
  put_le(stamped, payload.size(), 8);
  stamped += payload;
  put_le(stamped, hapticloc::fnv1a64(payload.data(), payload.size()), 8);
  try_load(path, stamped);
  return 0;
}
