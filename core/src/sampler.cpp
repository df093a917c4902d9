#include <voxfuse/core/volume.hpp>

#include <cmath>

namespace voxfuse {

SdfSampler::SdfSampler(const Volume& volume)
    : volume_(volume),
      acc_(volume.grid().getConstAccessor()),
      codec_(volume.codec()),
      inv_voxel_(1.0 / volume.voxel_size_m()) {}

std::optional<SdfSample> SdfSampler::Sample(const Eigen::Vector3d& p_world, float min_weight) const {
  if (!volume_.InIndexRange(p_world)) return std::nullopt;
  const Eigen::Vector3d ijk = p_world * inv_voxel_;
  const Eigen::Vector3d base = ijk.array().floor();
  const Eigen::Vector3d f = ijk - base;  // fractional position inside the cell of 8 voxel centres
  const openvdb::Coord origin(static_cast<int>(base.x()), static_cast<int>(base.y()), static_cast<int>(base.z()));

  // Corner c = (dx, dy, dz) with bit 0 = x, bit 1 = y, bit 2 = z.
  float v[8];
  float min_w = std::numeric_limits<float>::max();
  for (int c = 0; c < 8; ++c) {
    const openvdb::Coord corner = origin.offsetBy(c & 1, (c >> 1) & 1, (c >> 2) & 1);
    std::int32_t packed;
    if (!acc_.probeValue(corner, packed)) return std::nullopt;  // unobserved corner
    const float w = VoxelCodec::Weight(packed);
    if (w <= 0.0f || w < min_weight) return std::nullopt;
    v[c] = codec_.Sdf(packed);
    min_w = std::min(min_w, w);
  }
  const double fx = f.x(), fy = f.y(), fz = f.z();
  // Interpolate along x, then y, then z; the partial derivatives follow from the same factors.
  const double x00 = v[0] + fx * (v[1] - v[0]), x10 = v[2] + fx * (v[3] - v[2]);
  const double x01 = v[4] + fx * (v[5] - v[4]), x11 = v[6] + fx * (v[7] - v[6]);
  const double y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
  const double value = y0 + fz * (y1 - y0);

  const double dx00 = v[1] - v[0], dx10 = v[3] - v[2], dx01 = v[5] - v[4], dx11 = v[7] - v[6];
  const double dx_y0 = dx00 + fy * (dx10 - dx00), dx_y1 = dx01 + fy * (dx11 - dx01);
  const double ddx = dx_y0 + fz * (dx_y1 - dx_y0);
  const double ddy = (x10 - x00) + fz * ((x11 - x01) - (x10 - x00));
  const double ddz = y1 - y0;

  SdfSample sample;
  sample.sdf_m = static_cast<float>(value);
  sample.gradient = Eigen::Vector3f(ddx, ddy, ddz) * static_cast<float>(inv_voxel_);
  sample.weight = min_w;
  return sample;
}

}  // namespace voxfuse
