// Marching cubes on the packed grid: one vertex per zero crossing (FindZeroCrossings), triangles per cube of
// eight observed voxels. The case table is built once by tracing the surface's boundary around the cube's faces.
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace voxfuse {
namespace {

// Corner k of a cube sits at offset (k & 1, k >> 1 & 1, k >> 2 & 1) from its lowest corner. Edge 4 * axis + j
// runs along `axis` from the corner whose other two bits are j (lower axis in bit 0).
constexpr int EdgeOf(int a, int b) {
  const int diff = a ^ b;
  const int axis = diff == 1 ? 0 : diff == 2 ? 1 : 2;
  const int lo = a < b ? a : b;
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  const int first = u < v ? u : v, second = u < v ? v : u;
  return 4 * axis + ((lo >> first) & 1) + 2 * ((lo >> second) & 1);
}

struct CaseTable {
  // triangles[c] lists edge triples for the cube whose negative corners are the set bits of c.
  std::array<std::vector<std::array<int, 3>>, 256> triangles;

  CaseTable() {
    for (int c = 0; c < 256; ++c) {
      const auto negative = [c](int k) { return (c >> k & 1) != 0; };
      // On each face, walk its corners counter-clockwise seen from outside; the surface's trace on the face runs
      // from an edge where the walk leaves the negative region to one where it enters it, so that the negative
      // region is on its left. Where a face has four crossings, each negative corner is cut off on its own: the
      // choice depends only on the face, so the two cubes sharing a face agree and the mesh has no cracks.
      std::array<int, 12> next;
      next.fill(-1);
      for (int axis = 0; axis < 3; ++axis) {
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;  // e_u x e_v = e_axis
        for (int side = 0; side < 2; ++side) {
          std::array<int, 4> ring;
          const int uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
          for (int i = 0; i < 4; ++i) {
            const int k = side ? i : (4 - i) % 4;  // reversed on the low side, whose outward normal is -e_axis
            ring[i] = (side << axis) | (uv[k][0] << u) | (uv[k][1] << v);
          }
          for (int i = 0; i < 4; ++i) {
            const int a = ring[i], b = ring[(i + 1) % 4];
            if (!negative(a) || negative(b)) continue;  // exit: negative -> positive
            // Around the negative corner a, walk back to where the ring entered its negative region.
            int j = i;
            while (negative(ring[(j + 3) % 4])) j = (j + 3) % 4;
            next[EdgeOf(a, b)] = EdgeOf(ring[(j + 3) % 4], ring[j]);
          }
        }
      }
      // Every crossing edge leaves the negative region on one of its two faces and enters it on the other, so
      // `next` is a permutation of the crossing edges; each cycle bounds one patch of surface.
      std::array<bool, 12> done{};
      for (int start = 0; start < 12; ++start) {
        if (next[start] < 0 || done[start]) continue;
        std::vector<int> loop;
        for (int e = start; !done[e]; e = next[e]) {
          done[e] = true;
          loop.push_back(e);
          if (next[e] < 0) throw std::logic_error("marching cubes: open trace in case " + std::to_string(c));
        }
        // The loop turns counter-clockwise around the negative side; triangles face the positive side.
        for (size_t i = 1; i + 1 < loop.size(); ++i) triangles[c].push_back({loop[0], loop[i + 1], loop[i]});
      }
    }
  }
};

const CaseTable& Cases() {
  static const CaseTable table;
  return table;
}

struct CoordHash {
  size_t operator()(const openvdb::Coord& c) const {
    return static_cast<size_t>(c.x()) * 73856093u ^ static_cast<size_t>(c.y()) * 19349663u ^
           static_cast<size_t>(c.z()) * 83492791u;
  }
};

}  // namespace

TriangleMesh ExtractMesh(const Volume& volume, const MeshConfig& config) {
  Require(std::isfinite(config.min_weight) && config.min_weight >= 0.0f,
          "ExtractMesh: min_weight must be finite and >= 0");
  Require(config.max_jump_truncations > 0.0f, "ExtractMesh: max_jump_truncations must be positive");
  TriangleMesh mesh;
  if (volume.empty()) return mesh;
  const CaseTable& cases = Cases();
  const int threads = ThreadCount(config.num_threads);

  ZeroCrossingConfig zc;
  zc.min_weight = config.min_weight;
  zc.max_jump_voxels = config.max_jump_truncations * static_cast<float>(volume.truncation_m() / volume.voxel_size_m());
  zc.num_threads = config.num_threads;
  const std::vector<ZeroCrossing> crossings = FindZeroCrossings(volume, zc);
  if (crossings.empty()) return mesh;
  // Crossings come grouped by leaf, each group in (voxel offset, axis) order: a leaf's range is found by hash
  // and an edge inside it by binary search.
  std::unordered_map<openvdb::Coord, std::pair<int, int>, CoordHash> leaf_range;
  for (int i = 0; i < static_cast<int>(crossings.size()); ++i) {
    const openvdb::Coord origin = crossings[i].voxel & ~(Volume::Leaf::DIM - 1);
    auto [it, inserted] = leaf_range.try_emplace(origin, i, i + 1);
    if (!inserted) it->second.second = i + 1;
  }
  auto edge_key = [](const openvdb::Coord& voxel, int axis) {
    return static_cast<int>(Volume::Leaf::coordToOffset(voxel)) * 3 + axis;
  };
  auto find_vertex = [&](const openvdb::Coord& voxel, int axis) -> int {
    const auto it = leaf_range.find(voxel & ~(Volume::Leaf::DIM - 1));
    if (it == leaf_range.end()) return -1;
    const int key = edge_key(voxel, axis);
    int lo = it->second.first, hi = it->second.second;
    while (lo < hi) {
      const int mid = (lo + hi) / 2;
      if (edge_key(crossings[mid].voxel, crossings[mid].axis) < key)
        lo = mid + 1;
      else
        hi = mid;
    }
    return lo < it->second.second && edge_key(crossings[lo].voxel, crossings[lo].axis) == key ? lo : -1;
  };

  std::vector<const Volume::Leaf*> leaves;
  leaves.reserve(volume.LeafCount());
  for (auto leaf = volume.grid().tree().cbeginLeaf(); leaf; ++leaf) leaves.push_back(leaf.getLeaf());
  const float min_weight = std::max(config.min_weight, 1e-12f);
  std::vector<std::vector<Eigen::Vector3i>> per_leaf(leaves.size());
#pragma omp parallel num_threads(threads)
  {
    auto acc = volume.grid().getConstAccessor();
#pragma omp for schedule(dynamic, 16)
    for (long long li = 0; li < static_cast<long long>(leaves.size()); ++li) {
      std::vector<Eigen::Vector3i>& out = per_leaf[static_cast<size_t>(li)];
      for (auto voxel = leaves[static_cast<size_t>(li)]->cbeginValueOn(); voxel; ++voxel) {
        if (VoxelCodec::Weight(*voxel) < min_weight) continue;
        const openvdb::Coord base = voxel.getCoord();
        // A cube is meshed only when all eight corners are observed: elsewhere the sign is unknown.
        int config_bits = *voxel < 0 ? 1 : 0;  // packed sdf sits in the high bits: the sign is the value's
        bool observed = true;
        for (int k = 1; k < 8 && observed; ++k) {
          std::int32_t packed;
          const openvdb::Coord corner = base.offsetBy(k & 1, k >> 1 & 1, k >> 2 & 1);
          observed = acc.probeValue(corner, packed) && VoxelCodec::Weight(packed) >= min_weight;
          config_bits |= (packed < 0 ? 1 : 0) << k;
        }
        if (!observed || config_bits == 0 || config_bits == 255) continue;
        const auto& tris = cases.triangles[config_bits];
        std::array<int, 12> vertex;
        vertex.fill(-2);
        bool complete = true;
        auto vertex_of = [&](int edge) {
          if (vertex[edge] == -2) {
            const int axis = edge / 4, u = (axis + 1) % 3, v = (axis + 2) % 3;
            openvdb::Coord origin = base;
            origin[std::min(u, v)] += edge & 1;
            origin[std::max(u, v)] += edge >> 1 & 1;
            vertex[edge] = find_vertex(origin, axis);
          }
          return vertex[edge];
        };
        for (const auto& t : tris) complete &= vertex_of(t[0]) >= 0 && vertex_of(t[1]) >= 0 && vertex_of(t[2]) >= 0;
        // A crossing FindZeroCrossings dropped is a seam between two truncation bands: no surface in this cube.
        if (!complete) continue;
        for (const auto& t : tris) out.emplace_back(vertex[t[0]], vertex[t[1]], vertex[t[2]]);
      }
    }
  }

  // Vertices in order of first use, so the mesh holds only those its triangles reference.
  std::vector<int> remap(crossings.size(), -1);
  const double h = volume.voxel_size_m();
  for (const auto& triangles : per_leaf) {
    for (const Eigen::Vector3i& t : triangles) {
      Eigen::Vector3i out;
      for (int j = 0; j < 3; ++j) {
        int& index = remap[static_cast<size_t>(t[j])];
        if (index < 0) {
          const ZeroCrossing& c = crossings[static_cast<size_t>(t[j])];
          Eigen::Vector3d p(c.voxel.x(), c.voxel.y(), c.voxel.z());
          p[c.axis] += c.t;
          index = static_cast<int>(mesh.vertices.size());
          mesh.vertices.push_back(p * h);
        }
        out[j] = index;
      }
      mesh.triangles.push_back(out);
    }
  }

  // Normals: the SDF gradient where its trilinear stencil is observed, else the mean of the faces around.
  const long long n = static_cast<long long>(mesh.vertices.size());
  mesh.vertex_normals.assign(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d face =
        (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (int j = 0; j < 3; ++j) mesh.vertex_normals[t[j]] += face;
  }
#pragma omp parallel num_threads(threads)
  {
    SdfSampler sampler(volume);
#pragma omp for schedule(static)
    for (long long i = 0; i < n; ++i) {
      Eigen::Vector3d& normal = mesh.vertex_normals[static_cast<size_t>(i)];
      const auto s = sampler.Sample(mesh.vertices[static_cast<size_t>(i)], config.min_weight);
      if (s && s->gradient.norm() > 1e-6f) normal = s->gradient.cast<double>();
      if (normal.norm() > 0) normal.normalize();
    }
  }
  return mesh;
}

}  // namespace voxfuse
