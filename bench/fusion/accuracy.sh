#!/usr/bin/env bash
# Accuracy of voxfuse's fused meshes against the peers' (issue #12, point 4), on the real data:
#  (a) 7-Scenes, all 150 frames, 2 cm voxels / 8 cm truncation, `voxfuse fuse`, then the measured depth of every
#      10th frame against the mesh: median distance and share within 2 cm (mesh_accuracy depth = the measure of
#      ../shared/tools/depth_consistency.py, which also runs when python3 has open3d); Open3D's legacy
#      ScalableTSDFVolume fuses the same frames (open3d_fuse_depth) and is measured the same way (the issue
#      quotes 5.9 mm / 91.5 % for it from depth_consistency.py).
#  (b) the real lidar pair as a 20-scan KITTI log at 10 cm and 5 cm (truncation 3 voxels): share of the scan
#      points (world frame) within one voxel of voxfuse's mesh and of VDBFusion's mesh (vdbfusion_kitti).
#   bench/fusion/accuracy.sh BUILD_DIR [OUT_DIR]   (OUT_DIR default BUILD_DIR/accuracy)
# Environment: VOXFUSE_DATA_DIR (default ../shared/data beside the source tree), VOXFUSE_ACCURACY_THREADS (2).
set -euo pipefail
src="$(cd "$(dirname "$0")/../.." && pwd)"
build="$(cd "${1:?usage: accuracy.sh BUILD_DIR [OUT_DIR]}" && pwd)"
out="${2:-$build/accuracy}"
data="${VOXFUSE_DATA_DIR:-$src/../shared/data}"
tools="$src/../shared/tools"
threads="${VOXFUSE_ACCURACY_THREADS:-2}"
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}" CI=1  # CI: no progress bars
cmake --build "$build" -j2 --target voxfuse mesh_accuracy vdbfusion_kitti >/dev/null
voxfuse="$build/cli/voxfuse"
acc="$build/bench/fusion/mesh_accuracy"
vdb="$(find "$build" -type f -perm -u+x -name vdbfusion_kitti | head -1)"
mkdir -p "$out"

echo "== (a) 7-Scenes, 150 frames, 2 cm / 8 cm"
mkdir -p "$out/depth_2cm"
"$voxfuse" fuse --depth-log "$data/sevenscenes_tsdf_fusion" --voxel 0.02 --trunc 0.08 --threads "$threads" \
  --out "$out/depth_2cm" --json | tee "$out/depth_2cm/fuse.json"
echo "voxfuse mesh vs measured depth (mesh_accuracy depth, every 10th frame):"
"$acc" depth "$out/depth_2cm/mesh.ply" "$data/sevenscenes_tsdf_fusion" 10 | tee "$out/depth_2cm/accuracy.json"
if python3 -c 'import open3d' 2>/dev/null; then
  echo "voxfuse mesh, depth_consistency.py:"
  python3 "$tools/depth_consistency.py" "$out/depth_2cm/mesh.ply" "$data/sevenscenes_tsdf_fusion" 10
else
  echo "(python3 has no open3d: depth_consistency.py skipped; mesh_accuracy's sampled_* fields are its measure)"
fi
echo "Open3D ScalableTSDFVolume (issue #12, depth_consistency.py): median 5.9 mm, 91.5 % within 2 cm"
if cmake --build "$build" -j2 --target open3d_fuse_depth >/dev/null 2>&1; then
  mkdir -p "$out/depth_2cm_open3d"
  "$build/bench/fusion/open3d_fuse_depth" "$data/sevenscenes_tsdf_fusion" 0.02 0.08 "$out/depth_2cm_open3d/mesh.ply"
  echo "Open3D ScalableTSDFVolume mesh, same measure (mesh_accuracy depth):"
  "$acc" depth "$out/depth_2cm_open3d/mesh.ply" "$data/sevenscenes_tsdf_fusion" 10 | tee "$out/depth_2cm_open3d/accuracy.json"
else
  echo "(open3d_fuse_depth not built: no Open3D C++ package; Open3D's figure is the issue's)"
fi

echo "== (b) real lidar pair log (20 scans), truncation 3 voxels"
"$acc" pair-log "$data/lidar_pair_fast_gicp" "$out/pair_log" 10
for voxel in 0.10 0.05; do
  trunc="$(python3 -c "print(3 * $voxel)")"
  dir="$out/lidar_${voxel}"
  mkdir -p "$dir"
  "$voxfuse" fuse --kitti "$out/pair_log" --voxel "$voxel" --trunc "$trunc" --threads "$threads" --out "$dir" --json \
    > "$dir/fuse.json"
  "$vdb" "$out/pair_log" "$voxel" "$trunc" 20 "$dir/vdbfusion_mesh.ply" > "$dir/vdbfusion.json"
  ours="$("$acc" kitti "$dir/mesh.ply" "$out/pair_log" "$voxel")"
  theirs="$("$acc" kitti "$dir/vdbfusion_mesh.ply" "$out/pair_log" "$voxel")"
  echo "$ours" > "$dir/accuracy_voxfuse.json"
  echo "$theirs" > "$dir/accuracy_vdbfusion.json"
  echo "voxel $voxel m: voxfuse fuse $(cat "$dir/fuse.json")"
  echo "voxel $voxel m: vdbfusion_kitti $(cat "$dir/vdbfusion.json")"
  python3 - "$voxel" "$ours" "$theirs" <<'PY'
import json, sys
v, a, b = float(sys.argv[1]), json.loads(sys.argv[2]), json.loads(sys.argv[3])
print(f"voxel {v * 100:g} cm: scan points within one voxel of the mesh, in range [0.5, 100] m / all: "
      f"voxfuse {100 * a['share_in_range']:.1f} % / {100 * a['share_all']:.1f} %, "
      f"VDBFusion {100 * b['share_in_range']:.1f} % / {100 * b['share_all']:.1f} % "
      f"({a['points_in_range']} / {a['points']} points)")
PY
done
