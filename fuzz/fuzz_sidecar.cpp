// Fuzzes the sidecar reader and the simulator config reader: any bytes give a value or an
// InputError/ConfigError, never a crash or another exception (e.g. a JSON type error leaking out).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/sidecar.hpp"
#include "hapticloc/sim/sim_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // read_sidecar from a file: covers the JSON parse errors as well.
  static const std::string path = "/tmp/hapticloc_fuzz_sidecar_" + std::to_string(::getpid()) + ".json";
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const hapticloc::Sidecar s = hapticloc::read_sidecar(path);
    // What was accepted must serialize and read back.
    (void)hapticloc::sidecar_from_json(hapticloc::sidecar_to_json(s), "roundtrip.json");
  } catch (const hapticloc::InputError&) {
  } catch (const hapticloc::ConfigError&) {
  }
  const auto j = nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;
  try {
    const hapticloc::sim::SimConfig c = hapticloc::sim::sim_config_from_json(j);
    hapticloc::sim::validate(c);
    (void)hapticloc::sim::sim_config_from_json(hapticloc::sim::to_json(c));
  } catch (const hapticloc::ConfigError&) {
  } catch (const hapticloc::InputError&) {
  }
  return 0;
}
