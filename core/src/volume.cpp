#include <voxfuse/core/error.hpp>
#include <voxfuse/core/volume.hpp>

#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>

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

}  // namespace

Volume::Volume(const VolumeConfig& config) : config_(config), codec_(config.truncation_m) {
  InitializeOpenVdbOnce();
  ValidateConfig(config_);
  grid_ = Grid::create(codec_.Pack(static_cast<float>(config_.truncation_m), 0.0f));
  grid_->setName("tsdf_weight");
  grid_->setTransform(openvdb::math::Transform::createLinearTransform(config_.voxel_size_m));
}

Volume::Volume(const VolumeConfig& config, Grid::Ptr grid)
    : config_(config), codec_(config.truncation_m), grid_(std::move(grid)) {
  InitializeOpenVdbOnce();
  ValidateConfig(config_);
  Require(grid_ != nullptr, "Volume: a grid is required");
  grid_->setName("tsdf_weight");
  const double voxel = grid_->voxelSize()[0];
  Require(std::abs(voxel - config_.voxel_size_m) <= 1e-9 * config_.voxel_size_m,
          "Volume: grid voxel size " + std::to_string(voxel) + " disagrees with voxel_size_m " +
              std::to_string(config_.voxel_size_m));
  Require(grid_->background() == codec_.Pack(static_cast<float>(config_.truncation_m), 0.0f),
          "Volume: grid background is not (+truncation, weight 0)");
}

void Volume::EnableColor() {
  if (color_) return;
  color_ = openvdb::Vec3fGrid::create(openvdb::Vec3f(0.0f));
  color_->setName("color");
  color_->setTransform(grid_->transform().copy());
}

void Volume::SetColor(openvdb::Vec3fGrid::Ptr color) {
  Require(color != nullptr, "Volume::SetColor: null grid");
  Require(color->transform() == grid_->transform(), "Volume::SetColor: colour grid has a different transform");
  color_ = std::move(color);
  color_->setName("color");
}

std::optional<VoxelValue> Volume::GetVoxel(const openvdb::Coord& ijk) const {
  std::int32_t v;
  if (!grid_->tree().probeValue(ijk, v)) return std::nullopt;
  return VoxelValue{codec_.Sdf(v), VoxelCodec::Weight(v)};
}

void Volume::SetVoxel(const openvdb::Coord& ijk, float sdf_m, float weight) {
  grid_->tree().setValueOn(ijk, codec_.Pack(sdf_m, weight));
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
  size_t bytes = grid_->memUsage();
  if (color_) bytes += color_->memUsage();
  return bytes;
}

Eigen::AlignedBox3d Volume::BoundingBoxWorld() const {
  Eigen::AlignedBox3d box;  // empty
  if (grid_->activeVoxelCount() == 0) return box;
  const openvdb::CoordBBox bbox = grid_->evalActiveVoxelBoundingBox();
  const double half = 0.5 * config_.voxel_size_m;
  box.extend(IndexToWorld(Eigen::Vector3d(bbox.min().x(), bbox.min().y(), bbox.min().z())) -
             Eigen::Vector3d::Constant(half));
  box.extend(IndexToWorld(Eigen::Vector3d(bbox.max().x(), bbox.max().y(), bbox.max().z())) +
             Eigen::Vector3d::Constant(half));
  return box;
}

void Volume::PruneBelowWeight(float min_weight) {
  Require(std::isfinite(min_weight), "Volume::PruneBelowWeight: min_weight must be finite");
  const std::int32_t background = grid_->background();
  for (auto leaf = grid_->tree().beginLeaf(); leaf; ++leaf) {
    openvdb::Vec3fGrid::TreeType::LeafNodeType* color_leaf =
        color_ ? color_->tree().probeLeaf(leaf->origin()) : nullptr;
    for (auto voxel = leaf->beginValueOn(); voxel; ++voxel) {
      if (VoxelCodec::Weight(*voxel) >= min_weight) continue;
      const openvdb::Index pos = voxel.pos();
      leaf->setValueOff(pos, background);
      if (color_leaf) color_leaf->setValueOff(pos, openvdb::Vec3f(0.0f));
    }
  }
  if (color_) openvdb::tools::pruneInactive(color_->tree());
  openvdb::tools::pruneInactive(grid_->tree());
}

openvdb::FloatGrid::Ptr Volume::SdfFloatGrid() const {
  const float trunc = static_cast<float>(config_.truncation_m);
  auto sdf = openvdb::FloatGrid::create(trunc);
  sdf->setName("sdf");
  sdf->setTransform(grid_->transform().copy());
  sdf->setGridClass(openvdb::GRID_LEVEL_SET);
  sdf->setTree(std::make_shared<openvdb::FloatTree>(grid_->tree(), trunc, openvdb::TopologyCopy()));
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(sdf->tree());
  const VoxelCodec codec = codec_;
  const Grid::TreeType& packed = grid_->tree();
  leaves.foreach ([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
    const Leaf* src = packed.probeConstLeaf(leaf.origin());
    if (!src) return;
    const std::int32_t* in = src->buffer().data();
    float* out = leaf.buffer().data();
    for (openvdb::Index i = 0; i < Leaf::SIZE; ++i) out[i] = codec.Sdf(in[i]);
  });
  return sdf;
}

}  // namespace voxfuse
