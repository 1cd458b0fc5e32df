#pragma once
// The versioned binary map file written by `hapticloc train` (docs/map-format.md):
// magic "HAPTMAP\0", u32 format version, u64 payload size, payload, u64 FNV-1a checksum of payload.
// Little-endian. Loading rejects a wrong magic, a future version, a truncated file or a bad
// checksum with an InputError naming the file.
#include <cstdint>
#include <memory>
#include <string>

#include "hapticloc/map/haptic_map.hpp"

namespace hapticloc {

/// 2: adds the fitted parameters (MapConfig::fitted). 3: the same layout; fitted values may name a
/// sensor group (FittedParameter::group), which a version 2 reader would apply to the whole model,
/// hence the bump. Versions 1 (no fitted parameters) and 2 still load.
inline constexpr std::uint32_t kMapFormatVersion = 3;

/// Writes atomically (temporary + rename).
void save_map(const HapticMap& map, const std::string& path);
std::shared_ptr<const HapticMap> load_map(const std::string& path);

/// Checksum used by the format (FNV-1a 64).
std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t seed = 0xcbf29ce484222325ULL);

}  // namespace hapticloc
