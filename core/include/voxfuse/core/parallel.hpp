// Thread-count convention shared by every parallel operation: a config's num_threads of 0 means "OpenMP's
// default" (OMP_NUM_THREADS or all cores). OpenMP is required: voxfuse::core links OpenMP::OpenMP_CXX publicly and
// every parallel loop is an OpenMP pragma.
#pragma once

#include <voxfuse/core/error.hpp>

#include <omp.h>

#include <string>

namespace voxfuse {

/// Largest team a config may ask for: beyond it libgomp fails to create threads (or crashes) long before any
/// machine has the cores.
constexpr int kMaxThreads = 1024;

/// The team size to request for a config's num_threads (> 0 taken as is, 0 or negative = OpenMP default).
/// @throw voxfuse::Error when requested exceeds kMaxThreads.
inline int ThreadCount(int requested) {
  if (requested > kMaxThreads)
    throw Error("num_threads " + std::to_string(requested) + " exceeds the limit of " + std::to_string(kMaxThreads));
  return requested > 0 ? requested : omp_get_max_threads();
}

}  // namespace voxfuse
