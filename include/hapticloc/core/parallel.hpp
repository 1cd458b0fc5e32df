#pragma once
// parallel_for: body(i) for every i in [0, n), over `threads` OpenMP threads (static schedule) when
// more than one thread is asked for and there is more than one index, else as a plain loop. An
// OpenMP region entered with if(false) still makes libgomp allocate a team and enter the kernel
// (measured: about half of a 75-particle filter step), so the one-thread case never enters one.
// Each index runs exactly once either way: a body whose iterations are independent gives the same
// results for any thread count.
namespace hapticloc {

template <class Body>
void parallel_for(long n, int threads, Body&& body) {
#ifdef _OPENMP
  if (threads > 1 && n > 1) {
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long i = 0; i < n; ++i) body(i);
    return;
  }
#else
  (void)threads;  // a build without OpenMP has one thread
#endif
  for (long i = 0; i < n; ++i) body(i);
}

}  // namespace hapticloc
