// Settings and statistics shared by the depth-image and lidar-scan TSDF integrators.
#pragma once

#include <cstddef>

namespace voxfuse {

/// How much one observation counts, as a function of its signed distance sdf to the measured surface.
enum class Weighting {
  kConstant,       ///< weight 1 everywhere in the band
  kLinearDropoff,  ///< 1 for sdf >= 0, falling linearly to 0 at sdf = -truncation (behind the surface)
};

/// What one integration call did.
struct IntegrationStats {
  size_t points = 0;          ///< valid measurements used (pixels with depth in range, or scan points)
  size_t voxel_updates = 0;   ///< voxel running-average updates
  size_t leaves_touched = 0;  ///< 8^3 leaves that received at least one update
};

}  // namespace voxfuse
