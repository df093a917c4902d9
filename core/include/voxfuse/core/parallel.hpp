// Thread-count convention shared by every parallel operation: a config's num_threads of 0 means "OpenMP's
// default" (OMP_NUM_THREADS or all cores). OpenMP is required: voxfuse::core links OpenMP::OpenMP_CXX publicly and
// every parallel loop is an OpenMP pragma.
#pragma once

#include <omp.h>

namespace voxfuse {

/// The team size to request for a config's num_threads (> 0 taken as is, 0 = OpenMP default).
inline int ThreadCount(int requested) { return requested > 0 ? requested : omp_get_max_threads(); }

}  // namespace voxfuse
