// voxfuse detect --scene MAP.vdb|CLOUD --model MESH|CLOUD: find a known part, print its poses ranked.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/io/mesh_io.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/vdb_io.hpp>
#include <voxfuse/recognition/detect.hpp>
#include <voxfuse/recognition/part_model.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

namespace voxfuse::cli {
namespace {

std::string Extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

recognition::AxisAlignedBox ParseRoi(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError("--roi: '" + item + "' is not a number");
    }
  }
  if (v.size() != 6) throw UsageError("--roi expects xmin,ymin,zmin,xmax,ymax,zmax");
  recognition::AxisAlignedBox box;
  box.min_m = {v[0], v[1], v[2]};
  box.max_m = {v[3], v[4], v[5]};
  if ((box.min_m.array() > box.max_m.array()).any()) throw UsageError("--roi: a minimum exceeds its maximum");
  return box;
}

// A mesh file (STL, OBJ, or a PLY with faces) is sampled uniformly; a cloud is used as it is.
PointCloud LoadModel(const std::string& path, double spacing_m, const NormalEstimationConfig& normals) {
  const std::string ext = Extension(path);
  recognition::MeshSamplingConfig sampling;
  sampling.spacing_m = spacing_m;
  if (ext == ".stl" || ext == ".obj") return recognition::SampleMeshSurface(io::ReadMesh(path), sampling);
  if (ext == ".ply") {
    const TriangleMesh mesh = io::ReadMesh(path);
    if (!mesh.triangles.empty()) return recognition::SampleMeshSurface(mesh, sampling);
  }
  return recognition::ModelFromCloud(io::ReadPointCloud(path), normals);
}

int Run(const std::vector<std::string>& raw) {
  Args args(
      "voxfuse detect --scene (MAP.vdb | CLOUD.pcd | CLOUD.ply) --model (MESH | CLOUD) [options]",
      {{"scene", "map (.vdb) or point cloud (.pcd, .ply) to search", true, false, ""},
       {"model", "the part: a mesh (.stl, .obj, .ply with faces) or a point cloud (.pcd, .ply)", true, false, ""},
       {"roi", "keep scene points in the box xmin,ymin,zmin,xmax,ymax,zmax (scene frame, metres)", true, false, ""},
       {"keypoints", "keypoint detector: uniform | iss | harris | sift", true, false, "uniform"},
       {"resolution",
        "scene resolution the parameters scale with [m] (default: the map's voxel size, "
        "or 0.005 for a cloud)",
        true, false, ""},
       {"shot-radius", "SHOT support radius [m] (default 12 x resolution)", true, false, ""},
       {"max-instances", "print at most this many instances", true, false, "10"},
       {"json", "print one JSON object", false, false, ""}},
      raw, 0);
  if (args.help()) {
    std::cout << "Finds a known part in a map or a point cloud: keypoints and SHOT descriptors on both, matching,\n"
                 "geometric-consistency grouping, RANSAC, refinement (on the SDF for a map, point-to-plane ICP\n"
                 "for a cloud) and verification. Instances are ranked best first (verified, then by score);\n"
                 "T_scene_model maps model points into the scene frame.\n\n"
              << args.HelpText();
    return 0;
  }
  if (!args.Has("scene") || !args.Has("model")) throw UsageError("--scene and --model are required");
  recognition::KeypointMethod method;
  try {
    method = recognition::ParseKeypointMethod(args.Get("keypoints"));
  } catch (const Error&) {
    throw UsageError("--keypoints must be uniform, iss, harris or sift");
  }
  const std::string scene_path = args.Get("scene");
  const bool is_map = Extension(scene_path) == ".vdb";
  std::unique_ptr<Volume> volume;
  recognition::DetectionScene scene;
  double resolution = 0.005;
  if (is_map) {
    volume = std::make_unique<Volume>(io::LoadVolume(scene_path));
    scene = recognition::DetectionScene::FromVolume(*volume);
    resolution = volume->voxel_size_m();
  } else {
    scene = recognition::DetectionScene::FromCloud(io::ReadPointCloud(scene_path));
  }
  if (args.Has("resolution")) resolution = args.GetPositive("resolution");
  recognition::DetectConfig config = recognition::DetectConfigForResolution(resolution, method);
  if (args.Has("shot-radius")) config.shot.support_radius_m = args.GetPositive("shot-radius");
  if (args.Has("roi")) config.roi = ParseRoi(args.Get("roi"));
  const long max_instances = args.GetInt("max-instances");
  if (max_instances < 0) throw UsageError("--max-instances must not be negative");

  const PointCloud model = LoadModel(args.Get("model"), resolution, config.normals);
  const recognition::DetectResult result = recognition::DetectPart(scene, model, config);
  const std::vector<recognition::Instance>& instances = result.instances;
  const recognition::DetectStats& stats = result.stats;
  const size_t shown = std::min(instances.size(), static_cast<size_t>(max_instances));

  if (args.Has("json")) {
    std::vector<JsonObject> list;
    for (size_t i = 0; i < shown; ++i) {
      const auto& inst = instances[i];
      JsonObject o;
      o.Add("T_scene_model", inst.T_scene_model)
          .Add("score", inst.score)
          .Add("surface_fraction", inst.surface_fraction)
          .Add("inliers", inst.inliers)
          .Add("group_size", inst.group_size)
          .Add("verified", inst.verified);
      list.push_back(o);
    }
    JsonObject json;
    json.Add("scene", scene_path)
        .Add("model", args.Get("model"))
        .Add("keypoints", recognition::ToString(method))
        .Add("resolution_m", resolution)
        .Add("scene_points", stats.scene_points)
        .Add("model_points", stats.model_points)
        .Add("scene_keypoints", stats.scene_keypoints)
        .Add("model_keypoints", stats.model_keypoints)
        .Add("correspondences", stats.correspondences)
        .Add("groups", stats.groups)
        .Add("instances", list);
    std::cout << json.str() << "\n";
    return 0;
  }
  std::cout << "scene " << scene_path << ": " << stats.scene_points << " points, " << stats.scene_keypoints
            << " keypoints; model " << stats.model_points << " points, " << stats.model_keypoints << " keypoints\n"
            << stats.correspondences << " correspondences, " << stats.groups << " groups, " << instances.size()
            << " instances\n"
            << "time: prepare " << stats.seconds_prepare << " s, SHOT " << stats.seconds_shot << " s, match "
            << stats.seconds_match << " s, group+RANSAC " << stats.seconds_group << " s, refine+verify "
            << stats.seconds_refine << " s\n";
  for (size_t i = 0; i < shown; ++i) {
    const auto& inst = instances[i];
    std::cout << "#" << i + 1 << (inst.verified ? " verified" : " rejected") << "  score " << inst.score * 1e3
              << " mm  surface " << inst.surface_fraction * 100 << " %  inliers " << inst.inliers << "  group "
              << inst.group_size << "\n"
              << "  t = [" << inst.T_scene_model.translation().transpose() << "] m\n  R = ["
              << inst.T_scene_model.linear().row(0) << "; " << inst.T_scene_model.linear().row(1) << "; "
              << inst.T_scene_model.linear().row(2) << "]\n";
  }
  return 0;
}

const bool kRegistered = RegisterCommand({"detect", "find a known part (mesh or cloud) in a map or point cloud", Run});

}  // namespace
}  // namespace voxfuse::cli
