#include "leaf_batch.hpp"

namespace voxfuse::fusion_detail {

LeafBatch::LeafBatch(Volume& volume, std::vector<openvdb::Coord> origins, bool with_color)
    : volume_(volume),
      origins_(std::move(origins)),
      slots_(origins_.size()),
      with_color_(with_color),
      tsdf_background_(volume.tsdf().background()) {
  auto& tsdf_tree = volume_.tsdf().tree();
  auto& weight_tree = volume_.weight().tree();
  auto* color_tree = with_color_ ? &volume_.color()->tree() : nullptr;
  for (size_t i = 0; i < origins_.size(); ++i) {
    Slot& slot = slots_[i];
    slot.refs.tsdf = tsdf_tree.probeLeaf(origins_[i]);
    // An active tile (e.g. from a loaded, pruned map) is densified so its value is kept.
    if (!slot.refs.tsdf && tsdf_tree.isValueOn(origins_[i])) slot.refs.tsdf = tsdf_tree.touchLeaf(origins_[i]);
    if (!slot.refs.tsdf) continue;  // allocated lazily by Acquire()
    // The grids share one topology, so an existing TSDF leaf implies the weight (and colour) leaves.
    slot.refs.weight = weight_tree.probeLeaf(origins_[i]);
    if (!slot.refs.weight) slot.refs.weight = weight_tree.touchLeaf(origins_[i]);
    if (color_tree) {
      slot.refs.color = color_tree->probeLeaf(origins_[i]);
      if (!slot.refs.color) slot.refs.color = color_tree->touchLeaf(origins_[i]);
    }
  }
}

LeafBatch::~LeafBatch() {
  for (Slot& slot : slots_) {
    if (!slot.is_new) continue;
    delete slot.refs.tsdf;
    delete slot.refs.weight;
    delete slot.refs.color;
  }
}

LeafRefs LeafBatch::Acquire(size_t i) {
  Slot& slot = slots_[i];
  if (!slot.refs.tsdf) {
    slot.is_new = true;
    slot.refs.tsdf = new FloatLeaf(origins_[i], tsdf_background_, false);
    slot.refs.weight = new FloatLeaf(origins_[i], 0.0f, false);
    if (with_color_) slot.refs.color = new ColorLeaf(origins_[i], openvdb::Vec3f(0.0f), false);
  }
  return slot.refs;
}

void LeafBatch::Commit() {
  auto& tsdf_tree = volume_.tsdf().tree();
  auto& weight_tree = volume_.weight().tree();
  for (Slot& slot : slots_) {
    if (!slot.refs.tsdf) continue;
    if (!slot.is_new) continue;
    if (slot.refs.tsdf->getValueMask().isOff()) {
      delete slot.refs.tsdf;
      delete slot.refs.weight;
      delete slot.refs.color;
    } else {
      tsdf_tree.addLeaf(slot.refs.tsdf);
      weight_tree.addLeaf(slot.refs.weight);
      if (slot.refs.color) volume_.color()->tree().addLeaf(slot.refs.color);
    }
    slot.refs = {};
    slot.is_new = false;
  }
}

}  // namespace voxfuse::fusion_detail
