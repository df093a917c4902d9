#include "leaf_batch.hpp"

namespace voxfuse::fusion_detail {

LeafBatch::LeafBatch(Volume& volume, std::vector<openvdb::Coord> origins, bool with_color)
    : volume_(volume),
      origins_(std::move(origins)),
      slots_(origins_.size()),
      with_color_(with_color),
      background_(volume.grid().background()) {
  auto& tree = volume_.grid().tree();
  auto* color_tree = with_color_ ? &volume_.color()->tree() : nullptr;
  for (size_t i = 0; i < origins_.size(); ++i) {
    Slot& slot = slots_[i];
    slot.refs.leaf = tree.probeLeaf(origins_[i]);
    // An active tile (e.g. from a loaded, pruned map) is densified so its value is kept.
    if (!slot.refs.leaf && tree.isValueOn(origins_[i])) slot.refs.leaf = tree.touchLeaf(origins_[i]);
    if (!slot.refs.leaf) continue;  // allocated lazily by Acquire()
    if (color_tree) {
      slot.refs.color = color_tree->probeLeaf(origins_[i]);
      if (!slot.refs.color) slot.refs.color = color_tree->touchLeaf(origins_[i]);
    }
  }
}

LeafBatch::~LeafBatch() {
  for (Slot& slot : slots_) {
    if (!slot.is_new) continue;
    delete slot.refs.leaf;
    delete slot.refs.color;
  }
}

LeafRefs LeafBatch::Acquire(size_t i) {
  Slot& slot = slots_[i];
  if (!slot.refs.leaf) {
    slot.is_new = true;
    slot.refs.leaf = new PackedLeaf(origins_[i], background_, false);
    if (with_color_) slot.refs.color = new ColorLeaf(origins_[i], openvdb::Vec3f(0.0f), false);
  }
  return slot.refs;
}

void LeafBatch::Commit() {
  auto& tree = volume_.grid().tree();
  for (Slot& slot : slots_) {
    if (!slot.is_new) continue;
    if (slot.refs.leaf->getValueMask().isOff()) {
      delete slot.refs.leaf;
      delete slot.refs.color;
    } else {
      tree.addLeaf(slot.refs.leaf);
      if (slot.refs.color) volume_.color()->tree().addLeaf(slot.refs.color);
    }
    slot.refs = {};
    slot.is_new = false;
  }
}

}  // namespace voxfuse::fusion_detail
