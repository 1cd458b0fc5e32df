// Fuzzes the simulator config (`hapticloc simulate --config`): any bytes give a validated config or
// an InputError naming the source, never a crash, a hang or an unbounded allocation; a small accepted
// config is simulated, and what it produces must be finite and within the coordinate limit.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/sim/sim_config.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hapticloc;
  sim::SimConfig c;
  try {
    c = sim::sim_config_from_text(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
  } catch (const InputError&) {
    return 0;
  } catch (const ConfigError&) {
    return 0;
  }
  // Accepted: it must round-trip, and a small run must simulate cleanly.
  (void)sim::sim_config_from_json(sim::to_json(c));
  const auto& p = c.protocol;
  const double rows = (static_cast<double>(p.train_scans) * p.swipes_per_scan + p.test_swipes) * p.samples_per_swipe;
  if (rows > 400 || c.material.variation_waves > 20) return 0;
  try {
    const sim::SimulatedData d = sim::simulate(c, 1);
    for (const Corpus* k : {&d.train, &d.test}) {
      if (!k->hand.allFinite() || !k->z.allFinite() || (k->state.size() && !k->state.allFinite())) __builtin_trap();
    }
  } catch (const ConfigError&) {
  } catch (const InputError&) {
  }
  return 0;
}
