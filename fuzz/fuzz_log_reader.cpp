// Fuzzes the CSV corpus/log reader: any bytes give rows or an InputError, never a crash.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/log_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Streaming reader, as localize uses it: with and without a state, NaN channels allowed or not,
  // with an expected layout (a map's channels) or the file's own.
  for (int mode = 0; mode < 4; ++mode) {
    std::istringstream in(text);
    try {
      hapticloc::LogReaderOptions o;
      o.require_state = mode == 0;
      o.allow_nonfinite_measurements = mode == 1;
      if (mode == 2) o.expected = hapticloc::ChannelLayout({"prop.a", "tact.s.0"});
      o.inches_per_unit = mode == 3 ? 0.0393700787 : 1.0;
      hapticloc::LogReader reader(in, "fuzz.csv", o);
      hapticloc::LogRow row;
      while (reader.next(row)) {
        if (row.z.size() != static_cast<Eigen::Index>(reader.channels().size())) __builtin_trap();
        if (!std::isfinite(row.t) || !std::isfinite(row.hand.x) || !std::isfinite(row.hand.y)) __builtin_trap();
        if (row.state && (!std::isfinite(row.state->x) || !std::isfinite(row.state->y))) __builtin_trap();
        if (!o.allow_nonfinite_measurements && !row.z.allFinite()) __builtin_trap();
      }
    } catch (const hapticloc::InputError&) {
    } catch (const hapticloc::ConfigError&) {
    }
  }
  // Whole-corpus reader (train, evaluate).
  std::istringstream in(text);
  try {
    hapticloc::CorpusReadOptions o;
    o.require_state = true;
    const hapticloc::Corpus c = hapticloc::read_corpus(in, "fuzz.csv", o);
    if (c.z.rows() != static_cast<Eigen::Index>(c.size()) || !c.has_state()) __builtin_trap();
  } catch (const hapticloc::InputError&) {
  } catch (const hapticloc::ConfigError&) {
  }
  return 0;
}
