// Keypoint diagnostics on the fused simulator engine, per detector: model and scene keypoint counts, the
// repeatability (fraction of model keypoints that, moved by the true pose, have a scene keypoint within
// `repeat_radius` = 2 voxels), and the descriptor match inlier ratio (correspondences whose scene keypoint lies
// within 2 voxels of the truly placed model keypoint), also among the part's scene keypoints only.
//   diag_keypoints_sim [seed=1] [voxel_m=0.005] [detectors=uniform,iss,harris,sift] [model=scan|fused]
#include "engine_fixture.hpp"  // test/recognition: the fused engines and the triplet model

#include <voxfuse/core/kdtree.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace vr = voxfuse::recognition;
using namespace voxfuse;

int main(int argc, char** argv) {
  const auto seed = static_cast<std::uint32_t>(argc > 1 ? std::atoi(argv[1]) : 1);
  const double voxel = argc > 2 ? std::atof(argv[2]) : 0.005;
  std::vector<vr::KeypointMethod> methods;
  std::stringstream names(argc > 3 ? argv[3] : "uniform,iss,harris,sift");
  for (std::string name; std::getline(names, name, ',');) methods.push_back(vr::ParseKeypointMethod(name));
  const std::string model_kind = argc > 4 ? argv[4] : "scan";

  const PointCloud model =
      model_kind == "fused" ? test::TripletModelFused(voxel)
      : model_kind.rfind("cone", 0) == 0
          ? test::TripletModel(voxel, test::TripletConeDirections(std::atof(model_kind.c_str() + 4)))
          : test::TripletModel(voxel);
  const auto engine = test::FuseEngine(seed, voxel);
  SurfacePointsConfig sp;
  sp.min_weight = 1.0f;
  const PointCloud scene = ExtractSurfacePoints(*engine.volume, sp);
  const Pose T = engine.T_world_part;
  const KdTree scene_tree(scene.points);
  const KdTree model_tree(model.points);
  // Scene points on the part: within 1.5 voxels of the truly placed model.
  std::vector<char> on_part(scene.size(), 0);
  for (size_t i = 0; i < scene.size(); ++i) {
    double d2 = 0;
    model_tree.Nearest(T.inverse() * scene.points[i], &d2);
    on_part[i] = d2 <= (1.5 * voxel) * (1.5 * voxel);
  }
  std::printf("seed %u model %s: %zu points; scene %zu points (%zu on the part)\n", seed, model_kind.c_str(),
              model.size(), scene.size(), static_cast<size_t>(std::count(on_part.begin(), on_part.end(), 1)));
  const double repeat_r = 2.0 * voxel;
  {
    // Descriptor agreement at identical locations: SHOT of scene points on the part vs SHOT of the model at the
    // same (truly placed) location, for several support radii.
    std::vector<Eigen::Vector3d> sk, mk;
    for (size_t i = 0; i < scene.size(); i += 7)
      if (on_part[i]) {
        sk.push_back(scene.points[i]);
        mk.push_back(T.inverse() * scene.points[i]);
      }
    double nd = 0;
    for (size_t i = 0; i < scene.size(); ++i)
      if (on_part[i])
        nd += scene.normals[i].dot(T.linear() * model.normals[model_tree.Nearest(T.inverse() * scene.points[i])]);
    std::printf("mean normal dot scene vs nearest model point %.3f\n",
                nd / std::count(on_part.begin(), on_part.end(), 1));
    for (double rr : {6.0, 8.0, 12.0, 16.0, 24.0}) {
      vr::ShotConfig sc;
      sc.support_radius_m = rr * voxel;
      const auto a = vr::ComputeShot(scene, scene_tree, sk, sc);
      const auto b = vr::ComputeShot(model, model_tree, mk, sc);
      double sum = 0, zdot = 0, xdot = 0, zdot_n = 0, xabs = 0, x1 = 0, x3 = 0, sum_zagree = 0, sum_zagree_best = 0;
      int n = 0, z_agree = 0;
      for (size_t i = 0; i < sk.size(); ++i) {
        if (!a.valid[i] || !b.valid[i]) continue;
        const Eigen::Matrix3d Rm = b.lrfs[i] * T.linear().transpose();  // model LRF rows in scene frame
        zdot += a.lrfs[i].row(2).dot(Rm.row(2));
        xdot += a.lrfs[i].row(0).dot(Rm.row(0));
        xabs += std::abs(a.lrfs[i].row(0).dot(Rm.row(0)));  // x axis agreement up to its sign
        // z axis oriented to the surface normal at the keypoint instead of the majority of offsets.
        const Eigen::Vector3d ns = scene.normals[scene_tree.Nearest(sk[i])];
        const Eigen::Vector3d nm = T.linear() * model.normals[model_tree.Nearest(mk[i])];
        const Eigen::Vector3d zs = a.lrfs[i].row(2).transpose(), zm = Rm.row(2).transpose();
        zdot_n += (zs.dot(ns) >= 0 ? zs : Eigen::Vector3d(-zs)).dot(zm.dot(nm) >= 0 ? zm : Eigen::Vector3d(-zm));
        // x sign by the (R - d)-weighted first / third moment of the offsets along x instead of the vote count.
        auto moment_sign = [&](const PointCloud& cloud, const KdTree& tree, const Eigen::Vector3d& c,
                               const Eigen::Vector3d& x, int power) {
          double m = 0;
          for (int j : tree.RadiusSearch(c, rr * voxel)) {
            const Eigen::Vector3d o = cloud.points[j] - c;
            m += (rr * voxel - o.norm()) * std::pow(o.dot(x), power);
          }
          return m >= 0 ? x : Eigen::Vector3d(-x);
        };
        const Eigen::Vector3d xs = a.lrfs[i].row(0).transpose(), xm_model = b.lrfs[i].row(0).transpose();
        x1 += moment_sign(scene, scene_tree, sk[i], xs, 1)
                  .dot(T.linear() * moment_sign(model, model_tree, mk[i], xm_model, 1));
        x3 += moment_sign(scene, scene_tree, sk[i], xs, 3)
                  .dot(T.linear() * moment_sign(model, model_tree, mk[i], xm_model, 3));
        double dot = 0, dot_rot = 0;
        for (int k = 0; k < vr::kShotSize; ++k) {
          dot += a.descriptors[i][k] * b.descriptors[i][k];
          // The model descriptor in its LRF turned 180 deg about z (x, y negated): azimuth sectors shift by 4,
          // i.e. volumes by 16 of 32 (11 slots each).
          dot_rot += a.descriptors[i][k] * b.descriptors[i][(k + 16 * 11) % vr::kShotSize];
        }
        sum += dot;
        if (a.lrfs[i].row(2).dot(Rm.row(2)) > 0.0) {
          ++z_agree;
          sum_zagree += dot;
          sum_zagree_best += std::max(dot, dot_rot);
        }
        ++n;
      }
      std::printf(
          "SHOT radius %.0f voxels: mean cosine scene vs model at the same point %.3f over %d; LRF z dot %.2f x dot "
          "%.2f"
          " |x dot| %.2f; z oriented to the normal: z dot %.2f; x by 1st / 3rd moment: x dot %.2f / %.2f\n",
          rr, sum / n, n, zdot / n, xdot / n, xabs / n, zdot_n / n, x1 / n, x3 / n);
      std::printf("    where the z axes agree (%d): mean cosine %.3f, best of both x signs %.3f\n", z_agree,
                  sum_zagree / std::max(1, z_agree), sum_zagree_best / std::max(1, z_agree));
    }
  }
  for (auto method : methods) {
    const auto cfg = test::EngineDetectConfig(method, voxel);
    const auto t0 = std::chrono::steady_clock::now();
    const auto mk_idx = vr::DetectKeypoints(model, cfg.model_keypoints);
    const auto sk_idx = vr::DetectKeypoints(scene, cfg.scene_keypoints);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto mk = vr::Gather(model.points, mk_idx);
    const auto sk = vr::Gather(scene.points, sk_idx);
    size_t sk_part = 0;
    for (int i : sk_idx) sk_part += on_part[i];
    const KdTree sk_tree(sk);
    // Repeatability over model keypoints whose placed position is on observed scene surface.
    size_t observed = 0, repeated = 0;
    for (const auto& m : mk) {
      double d2 = 0;
      scene_tree.Nearest(T * m, &d2);
      if (d2 > voxel * voxel) continue;
      ++observed;
      sk_tree.Nearest(T * m, &d2);
      repeated += d2 <= repeat_r * repeat_r;
    }
    const auto ms = vr::ComputeShot(model, model_tree, mk, cfg.shot);
    const auto ss = vr::ComputeShot(scene, scene_tree, sk, cfg.shot);
    auto view = [](const vr::ShotResult& r) {
      return vr::DescriptorView{r.descriptors.empty() ? nullptr : r.descriptors.front().data(), r.descriptors.size(),
                                static_cast<size_t>(vr::kShotSize)};
    };
    const auto corr = vr::MatchDescriptors(view(ms), view(ss), cfg.match);
    size_t good = 0, on_part_corr = 0;
    for (const auto& c : corr) {
      const bool ok = (T * mk[c.model_index] - sk[c.scene_index]).norm() <= repeat_r;
      good += ok;
      on_part_corr += on_part[sk_idx[c.scene_index]];
    }
    // For each valid scene keypoint on the part: rank (in descriptor distance over all model keypoints) of the
    // best model keypoint within repeat_r of its true position.
    size_t ranked = 0, rank0 = 0, rank4 = 0, rank19 = 0, no_counterpart = 0;
    for (size_t s = 0; s < sk.size(); ++s) {
      if (!on_part[sk_idx[s]] || !ss.valid[s]) continue;
      const Eigen::Vector3d m_true = T.inverse() * sk[s];
      std::vector<std::pair<float, int>> d;  // (distance, is counterpart)
      for (size_t m = 0; m < mk.size(); ++m) {
        if (!ms.valid[m]) continue;
        float d2 = 0;
        for (int k = 0; k < vr::kShotSize; ++k)
          d2 += (ms.descriptors[m][k] - ss.descriptors[s][k]) * (ms.descriptors[m][k] - ss.descriptors[s][k]);
        d.push_back({d2, (mk[m] - m_true).norm() <= repeat_r ? 1 : 0});
      }
      std::sort(d.begin(), d.end());
      int rank = -1;
      for (size_t r = 0; r < d.size(); ++r)
        if (d[r].second) {
          rank = static_cast<int>(r);
          break;
        }
      if (rank < 0) {
        ++no_counterpart;
        continue;
      }
      ++ranked;
      rank0 += rank == 0;
      rank4 += rank < 5;
      rank19 += rank < 20;
    }
    std::printf("         part scene kp with a model counterpart %zu (none %zu): rank 0 %zu, <5 %zu, <20 %zu\n", ranked,
                no_counterpart, rank0, rank4, rank19);
    std::printf(
        "%-8s model kp %5zu  scene kp %5zu (on part %4zu)  repeat %4zu/%4zu = %.2f  corr %5zu  true %4zu (%.3f)  "
        "corr on part %4zu  | kp %.2f s\n",
        vr::ToString(method).c_str(), mk.size(), sk.size(), sk_part, repeated, observed,
        observed ? double(repeated) / observed : 0.0, corr.size(), good,
        corr.empty() ? 0.0 : double(good) / corr.size(), on_part_corr, sec);
  }
  return 0;
}
