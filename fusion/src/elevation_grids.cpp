#include <voxfuse/fusion/elevation_grids.hpp>

#include "elevation_map_writer.hpp"

#include <voxfuse/core/error.hpp>

#include <string>

namespace voxfuse {
namespace {

template <typename GridT>
typename GridT::Ptr MakeLayer(const std::string& name, const ElevationMap& map) {
  auto grid = GridT::create(typename GridT::ValueType(0));
  grid->setName(name);
  const double c = map.cell_size_m();
  auto transform = openvdb::math::Transform::createLinearTransform(c);
  const Eigen::Vector3d o = map.origin_world();
  transform->postTranslate(openvdb::Vec3d(o.x() + 0.5 * c, o.y() + 0.5 * c, o.z()));
  grid->setTransform(transform);
  return grid;
}

template <typename GridT>
typename GridT::Ptr FindLayer(const openvdb::GridPtrVec& grids, const std::string& name) {
  for (const auto& g : grids)
    if (g && g->getName() == name) {
      auto typed = openvdb::gridPtrCast<GridT>(g);
      Require(typed != nullptr, "elevation map grids: layer '" + name + "' has the wrong value type");
      return typed;
    }
  throw Error("elevation map grids: layer '" + name + "' is missing");
}

}  // namespace

openvdb::GridPtrVec ElevationMapToGrids(const ElevationMap& map) {
  openvdb::initialize();
  auto mean = MakeLayer<openvdb::FloatGrid>("mean_m", map);
  auto variance = MakeLayer<openvdb::FloatGrid>("variance_m2", map);
  auto lo = MakeLayer<openvdb::FloatGrid>("min_m", map);
  auto hi = MakeLayer<openvdb::FloatGrid>("max_m", map);
  auto count = MakeLayer<openvdb::Int32Grid>("count", map);
  auto gated = MakeLayer<openvdb::Int32Grid>("gated", map);
  auto time = MakeLayer<openvdb::DoubleGrid>("time_s", map);
  auto a_mean = mean->getAccessor(), a_var = variance->getAccessor(), a_lo = lo->getAccessor(),
       a_hi = hi->getAccessor();
  auto a_count = count->getAccessor(), a_gated = gated->getAccessor();
  auto a_time = time->getAccessor();
  for (size_t q = 0; q < map.size(); ++q) {
    const ElevationCell& cell = map.cells()[q];
    const openvdb::Coord c(map.keys()[q].i, map.keys()[q].j, 0);
    a_mean.setValue(c, cell.mean_m);
    a_var.setValue(c, cell.variance_m2);
    a_lo.setValue(c, cell.min_m);
    a_hi.setValue(c, cell.max_m);
    a_count.setValue(c, static_cast<std::int32_t>(cell.count));
    a_gated.setValue(c, static_cast<std::int32_t>(cell.gated));
    a_time.setValue(c, cell.time_s);
  }
  const Eigen::Vector3d o = map.origin_world();
  mean->insertMeta("voxfuse_dem", openvdb::BoolMetadata(true));
  mean->insertMeta("cell_size_m", openvdb::DoubleMetadata(map.cell_size_m()));
  mean->insertMeta("origin_world", openvdb::Vec3DMetadata(openvdb::Vec3d(o.x(), o.y(), o.z())));
  mean->insertMeta("has_origin", openvdb::BoolMetadata(map.has_origin()));
  mean->insertMeta("units", openvdb::StringMetadata(map.config().units));
  return {mean, variance, lo, hi, count, gated, time};
}

ElevationMap ElevationMapFromGrids(const openvdb::GridPtrVec& grids) {
  auto mean = FindLayer<openvdb::FloatGrid>(grids, "mean_m");
  auto variance = FindLayer<openvdb::FloatGrid>(grids, "variance_m2");
  auto lo = FindLayer<openvdb::FloatGrid>(grids, "min_m");
  auto hi = FindLayer<openvdb::FloatGrid>(grids, "max_m");
  auto count = FindLayer<openvdb::Int32Grid>(grids, "count");
  auto gated = FindLayer<openvdb::Int32Grid>(grids, "gated");
  auto time = FindLayer<openvdb::DoubleGrid>(grids, "time_s");
  const auto cell_meta = mean->getMetadata<openvdb::DoubleMetadata>("cell_size_m");
  const auto origin_meta = mean->getMetadata<openvdb::Vec3DMetadata>("origin_world");
  const auto units_meta = mean->getMetadata<openvdb::StringMetadata>("units");
  const auto has_origin_meta = mean->getMetadata<openvdb::BoolMetadata>("has_origin");
  Require(cell_meta && origin_meta && units_meta, "elevation map grids: 'mean_m' lacks cell_size_m/origin_world/units");
  ElevationMapConfig config;
  config.cell_size_m = cell_meta->value();
  const openvdb::Vec3d o = origin_meta->value();
  if (!has_origin_meta || has_origin_meta->value()) config.origin_world = Eigen::Vector3d(o.x(), o.y(), o.z());
  config.units = units_meta->value();
  ElevationMap map(config);
  const size_t active = mean->activeVoxelCount();
  for (const auto& layer : {openvdb::GridBase::Ptr(variance), openvdb::GridBase::Ptr(lo), openvdb::GridBase::Ptr(hi),
                            openvdb::GridBase::Ptr(count), openvdb::GridBase::Ptr(gated), openvdb::GridBase::Ptr(time)})
    Require(layer->activeVoxelCount() == active,
            "elevation map grids: layer '" + layer->getName() + "' has a different number of cells than 'mean_m'");
  auto a_var = variance->getConstAccessor(), a_lo = lo->getConstAccessor(), a_hi = hi->getConstAccessor();
  auto a_count = count->getConstAccessor(), a_gated = gated->getConstAccessor();
  auto a_time = time->getConstAccessor();
  const internal::ElevationMapWriter writer(map);
  for (auto it = mean->cbeginValueOn(); it; ++it) {
    const openvdb::Coord c = it.getCoord();
    Require(c.z() == 0, "elevation map grids: 'mean_m' has a cell off the k = 0 slab");
    Require(a_var.isValueOn(c) && a_count.isValueOn(c) && a_time.isValueOn(c),
            "elevation map grids: layers disagree in topology");
    ElevationCell& cell = writer.cells()[static_cast<size_t>(writer.FindOrInsert({c.x(), c.y()}))];
    cell.mean_m = *it;
    cell.variance_m2 = a_var.getValue(c);
    cell.min_m = a_lo.getValue(c);
    cell.max_m = a_hi.getValue(c);
    Require(a_count.getValue(c) >= 0 && a_gated.getValue(c) >= 0, "elevation map grids: negative point count");
    cell.count = static_cast<std::uint32_t>(a_count.getValue(c));
    cell.gated = static_cast<std::uint32_t>(a_gated.getValue(c));
    cell.time_s = a_time.getValue(c);
  }
  return map;
}

}  // namespace voxfuse
