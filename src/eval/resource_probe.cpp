#include "hapticloc/eval/resource_probe.hpp"

#include <sched.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <vector>

namespace hapticloc {

BandwidthProbe measure_memory_bandwidth(std::size_t array_bytes, int repeats) {
  const std::size_t n = std::max<std::size_t>(array_bytes / sizeof(double), 1024);
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  BandwidthProbe p;
  p.array_bytes = n * sizeof(double);
  p.repeats = std::max(1, repeats);
  // Small arrays (cache-resident) are swept several times per timed pass so a pass lasts long
  // enough for the clock; large ones once.
  const std::size_t sweeps = std::clamp<std::size_t>((std::size_t{32} << 20) / p.array_bytes, 1, 100000);
  double best = 0.0;
  volatile double sink = 0.0;  // keeps the passes observable
  for (int r = 0; r <= p.repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < sweeps; ++k) {
      const double s = 1.0 + 1e-9 * static_cast<double>(k + 1);
      for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + s * c[i];
      sink = sink + a[k % n];
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r > 0 && dt > 0.0)  // r = 0: warm-up
      best = std::max(best, 3.0 * static_cast<double>(p.array_bytes) * static_cast<double>(sweeps) / dt);
  }
  p.bytes_per_s = best;
  return p;
}

bool reset_peak_rss() {
  std::ofstream f("/proc/self/clear_refs");
  if (!f) return false;
  f << "5";
  f.flush();
  return static_cast<bool>(f);
}

std::size_t peak_rss_bytes() {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmHWM:", 0) == 0) return static_cast<std::size_t>(std::stoull(line.substr(6))) * 1024;  // kB
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) == 0) return static_cast<std::size_t>(u.ru_maxrss) * 1024;
  return 0;
}

int cpus_allowed() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return CPU_COUNT(&set);
}

}  // namespace hapticloc
