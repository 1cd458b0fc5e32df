// Reading the paper's training-scan size (25,000 rows x 19 channels) as a CSV corpus and as a map
// file: the timings that used to be unit-test assertions. Run: bench_io --benchmark_filter=...
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>
#include <string>
#include <unistd.h>

#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/map/map_file.hpp"

namespace {
using namespace hapticloc;

Corpus big_corpus() {
  Corpus c;
  c.source = "bench.csv";
  std::vector<std::string> names{"prop.a"};
  for (int k = 1; k < 19; ++k) names.push_back("tact.s." + std::to_string(k));
  c.channels = ChannelLayout(names);
  Rng rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<LogRow> rows(25000);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    LogRow& r = rows[i];
    r.t = 0.01 * static_cast<double>(i);
    r.hand = {u(rng), u(rng)};
    r.state = r.hand;
    r.z = Measurement(19);
    for (Eigen::Index k = 0; k < 19; ++k) r.z[k] = u(rng);
  }
  c.append(rows);
  return c;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("hapticloc_bench_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

void BM_ReadCorpus25k(benchmark::State& state) {
  const std::string path = temp_path("c.csv");
  write_corpus(path, big_corpus());
  for (auto _ : state) benchmark::DoNotOptimize(read_corpus(path).size());
  std::filesystem::remove(path);
  std::filesystem::remove(sidecar_path(path));
}
BENCHMARK(BM_ReadCorpus25k)->Unit(benchmark::kMillisecond);

void BM_LoadMap25k(benchmark::State& state) {
  const std::string path = temp_path("m.hlmap");
  save_map(*HapticMap::build(big_corpus()), path);
  for (auto _ : state) benchmark::DoNotOptimize(load_map(path)->size());
  std::filesystem::remove(path);
}
BENCHMARK(BM_LoadMap25k)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
