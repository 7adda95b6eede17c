// Parallel loops over independent items with OpenMP. Each iteration gets the index of its thread so it
// can use that thread's own solver state (KDL solvers are not thread-safe). An exception thrown in any
// iteration is carried out of the parallel region and rethrown on the calling thread; the remaining
// iterations are skipped. Results must not depend on the schedule: iterations write only their own
// outputs.
#pragma once

#include <atomic>
#include <exception>
#include <mutex>

#ifdef SENSORPLAN_WITH_OPENMP
#include <omp.h>
#endif

namespace sensorplan {

// Threads a parallel loop will use when `requested` is <= 0 (all available) or a positive count.
inline int resolve_threads(int requested) {
#ifdef SENSORPLAN_WITH_OPENMP
  return requested > 0 ? requested : omp_get_max_threads();
#else
  (void)requested;
  return 1;
#endif
}

// Calls body(i, thread) for i in [0, n) on `threads` threads (see resolve_threads).
template <typename Body>
void parallel_for(long n, int threads, Body&& body) {
  const int nt = resolve_threads(threads);
  if (nt <= 1 || n <= 1) {
    for (long i = 0; i < n; ++i) body(i, 0);
    return;
  }
  std::exception_ptr error;
  std::once_flag once;
  std::atomic<bool> failed{false};
#ifdef SENSORPLAN_WITH_OPENMP
#pragma omp parallel for num_threads(nt) schedule(dynamic, 1)
#endif
  for (long i = 0; i < n; ++i) {
    if (failed.load(std::memory_order_relaxed)) continue;
    try {
#ifdef SENSORPLAN_WITH_OPENMP
      body(i, omp_get_thread_num());
#else
      body(i, 0);
#endif
    } catch (...) {
      std::call_once(once, [&] { error = std::current_exception(); });
      failed.store(true, std::memory_order_relaxed);
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace sensorplan
