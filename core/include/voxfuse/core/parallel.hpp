// Thread-count convention shared by every parallel operation: a config's num_threads of 0 means "OpenMP's
// default" (OMP_NUM_THREADS or all cores); builds without OpenMP run on one thread.
#pragma once

#ifdef _OPENMP
#include <omp.h>
#endif

namespace voxfuse {

/// The team size to request for a config's num_threads (> 0 taken as is, 0 = OpenMP default).
inline int ThreadCount(int requested) {
#ifdef _OPENMP
  return requested > 0 ? requested : omp_get_max_threads();
#else
  (void)requested;
  return 1;
#endif
}

}  // namespace voxfuse
