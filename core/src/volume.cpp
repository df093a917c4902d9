#include <voxfuse/core/error.hpp>
#include <voxfuse/core/volume.hpp>

#include <openvdb/tools/Prune.h>

#include <cmath>
#include <limits>
#include <mutex>

namespace voxfuse {

namespace {

void InitializeOpenVdbOnce() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

void ValidateConfig(const VolumeConfig& config) {
  Require(std::isfinite(config.voxel_size_m) && config.voxel_size_m > 1e-5 && config.voxel_size_m < 1e3,
          "Volume: voxel_size_m must be in (1e-5, 1e3) m, got " + std::to_string(config.voxel_size_m));
  Require(std::isfinite(config.truncation_m) && config.truncation_m >= config.voxel_size_m,
          "Volume: truncation_m must be finite and at least one voxel (" + std::to_string(config.voxel_size_m) +
              " m), got " + std::to_string(config.truncation_m));
}

Volume::Grid::Ptr MakeGrid(const char* name, float background, double voxel_size_m) {
  auto grid = Volume::Grid::create(background);
  grid->setName(name);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel_size_m));
  return grid;
}

}  // namespace

Volume::Volume(const VolumeConfig& config) : config_(config) {
  InitializeOpenVdbOnce();
  ValidateConfig(config_);
  tsdf_ = MakeGrid("tsdf", static_cast<float>(config_.truncation_m), config_.voxel_size_m);
  tsdf_->setGridClass(openvdb::GRID_LEVEL_SET);
  weight_ = MakeGrid("weight", 0.0f, config_.voxel_size_m);
}

Volume::Volume(const VolumeConfig& config, Grid::Ptr tsdf, Grid::Ptr weight)
    : config_(config), tsdf_(std::move(tsdf)), weight_(std::move(weight)) {
  InitializeOpenVdbOnce();
  ValidateConfig(config_);
  Require(tsdf_ && weight_, "Volume: tsdf and weight grids are required");
  const double tsdf_voxel = tsdf_->voxelSize()[0];
  Require(std::abs(tsdf_voxel - config_.voxel_size_m) <= 1e-9 * config_.voxel_size_m,
          "Volume: tsdf grid voxel size " + std::to_string(tsdf_voxel) + " disagrees with voxel_size_m " +
              std::to_string(config_.voxel_size_m));
  Require(tsdf_->transform() == weight_->transform(), "Volume: tsdf and weight grids have different transforms");
}

void Volume::EnableColor() {
  if (color_) return;
  color_ = openvdb::Vec3fGrid::create(openvdb::Vec3f(0.0f));
  color_->setName("color");
  color_->setTransform(tsdf_->transform().copy());
}

bool Volume::InIndexRange(const Eigen::Vector3d& p_world) const {
  // Leave a margin so that neighbours (i + 1) and leaf origins stay representable.
  constexpr double kLimit = static_cast<double>(std::numeric_limits<int32_t>::max()) - 1024.0;
  const Eigen::Vector3d ijk = WorldToIndex(p_world);
  return ijk.allFinite() && (ijk.array().abs() < kLimit).all();
}

openvdb::Coord Volume::WorldToCoord(const Eigen::Vector3d& p_world) const {
  if (!InIndexRange(p_world)) {
    throw Error("Volume: point (" + std::to_string(p_world.x()) + ", " + std::to_string(p_world.y()) + ", " +
                std::to_string(p_world.z()) + ") is not finite or outside the volume's index range at voxel size " +
                std::to_string(config_.voxel_size_m) + " m");
  }
  const Eigen::Vector3d ijk = WorldToIndex(p_world);
  return openvdb::Coord(static_cast<int>(std::lround(ijk.x())), static_cast<int>(std::lround(ijk.y())),
                        static_cast<int>(std::lround(ijk.z())));
}

size_t Volume::MemoryBytes() const {
  size_t bytes = tsdf_->memUsage() + weight_->memUsage();
  if (color_) bytes += color_->memUsage();
  return bytes;
}

Eigen::AlignedBox3d Volume::BoundingBoxWorld() const {
  Eigen::AlignedBox3d box;  // empty
  if (tsdf_->activeVoxelCount() == 0) return box;
  const openvdb::CoordBBox bbox = tsdf_->evalActiveVoxelBoundingBox();
  const double half = 0.5 * config_.voxel_size_m;
  box.extend(IndexToWorld(Eigen::Vector3d(bbox.min().x(), bbox.min().y(), bbox.min().z())) - Eigen::Vector3d::Constant(half));
  box.extend(IndexToWorld(Eigen::Vector3d(bbox.max().x(), bbox.max().y(), bbox.max().z())) + Eigen::Vector3d::Constant(half));
  return box;
}

void Volume::PruneBelowWeight(float min_weight) {
  Require(std::isfinite(min_weight), "Volume::PruneBelowWeight: min_weight must be finite");
  for (auto leaf = tsdf_->tree().beginLeaf(); leaf; ++leaf) {
    const auto* weight_leaf = weight_->tree().probeConstLeaf(leaf->origin());
    for (auto voxel = leaf->beginValueOn(); voxel; ++voxel) {
      const float w = weight_leaf ? weight_leaf->getValue(voxel.pos()) : 0.0f;
      if (w < min_weight) leaf->setValueOff(voxel.pos(), static_cast<float>(config_.truncation_m));
    }
  }
  // Mirror the TSDF's topology on the weight (and colour) grids, then drop empty leaves everywhere.
  for (auto leaf = weight_->tree().beginLeaf(); leaf; ++leaf) {
    const auto* tsdf_leaf = tsdf_->tree().probeConstLeaf(leaf->origin());
    for (auto voxel = leaf->beginValueOn(); voxel; ++voxel)
      if (!tsdf_leaf || !tsdf_leaf->isValueOn(voxel.pos())) leaf->setValueOff(voxel.pos(), 0.0f);
  }
  if (color_) {
    for (auto leaf = color_->tree().beginLeaf(); leaf; ++leaf) {
      const auto* tsdf_leaf = tsdf_->tree().probeConstLeaf(leaf->origin());
      for (auto voxel = leaf->beginValueOn(); voxel; ++voxel)
        if (!tsdf_leaf || !tsdf_leaf->isValueOn(voxel.pos())) leaf->setValueOff(voxel.pos(), openvdb::Vec3f(0.0f));
    }
    openvdb::tools::pruneInactive(color_->tree());
  }
  openvdb::tools::pruneInactive(tsdf_->tree());
  openvdb::tools::pruneInactive(weight_->tree());
}

}  // namespace voxfuse
