#pragma once
// Measurements of the machine a benchmark runs on, so docs/performance.md can relate a figure to a
// hardware bound: this core's streaming memory bandwidth, and the process's peak resident memory
// around a piece of work (map building). Linux: /proc/self/status and /proc/self/clear_refs.
#include <cstddef>

namespace hapticloc {

struct BandwidthProbe {
  std::size_t array_bytes = 0;   ///< size of each of the three arrays of the triad
  double bytes_per_s = 0.0;      ///< best of the repeats, counting 2 reads + 1 write per element
  int repeats = 0;
};

/// STREAM-style triad a[i] = b[i] + s * c[i] over three arrays of `array_bytes` each (one thread; small
/// arrays are swept repeatedly per pass so the cache level they fit in is what is measured),
/// best of `repeats` passes after one warm-up pass. Bytes counted: 24 per element (write-allocate
/// traffic not counted, as in STREAM), so the figure is a lower bound of what the core moves.
BandwidthProbe measure_memory_bandwidth(std::size_t array_bytes = std::size_t{64} << 20, int repeats = 5);

/// Resets the kernel's peak-RSS mark of this process (VmHWM) where Linux allows it (writes "5" to
/// /proc/self/clear_refs); returns false if it could not, in which case peak_rss_bytes() is the
/// peak since the process started.
bool reset_peak_rss();

/// Peak resident set of this process in bytes (VmHWM from /proc/self/status, else getrusage's
/// ru_maxrss); 0 if neither is available.
std::size_t peak_rss_bytes();

/// CPUs this process may run on (sched_getaffinity); 1-core figures are taken under `taskset -c 0`.
int cpus_allowed();

}  // namespace hapticloc
