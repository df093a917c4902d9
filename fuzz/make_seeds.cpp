// Writes the fuzz targets' seed corpus (corpus/<target>/) with voxfuse's own writers plus small text files: one
// small valid input per format and encoding, so fuzzing starts from files the readers accept.
// Usage: make_seeds OUT_DIR
#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/imu_csv.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/mesh_io.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/io/vdb_io.hpp>

#include <openvdb/openvdb.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using namespace voxfuse;

namespace {

std::string Slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void Put(const fs::path& file, const std::string& bytes) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << bytes;
}

PointCloud SmallCloud() {
  PointCloud cloud;
  for (int i = 0; i < 8; ++i) {
    cloud.points.emplace_back(0.25 * (i & 1), 0.5 * ((i >> 1) & 1), 1.0 + 0.125 * (i >> 2));
    cloud.colors.emplace_back(0.1f * i, 0.5f, 1.0f - 0.1f * i);
  }
  return cloud;
}

DepthImage SmallDepth() {
  DepthImage depth;
  depth.width = 8;
  depth.height = 6;
  depth.data.assign(48, 0.0f);
  for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = i % 7 == 0 ? 0.0f : 1.0f + 0.01f * i;
  return depth;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_seeds OUT_DIR\n";
    return 2;
  }
  openvdb::initialize();
  const fs::path out = argv[1];
  const fs::path tmp = out / ".tmp";
  fs::create_directories(tmp);
  const PointCloud cloud = SmallCloud();

  // Clouds: PCD ascii by hand; PLY binary by the writer and ascii by hand; LAS formats 0 and 2 by the writer.
  Put(out / "pcd/ascii.pcd",
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n0 0 1\n0.5 0 1\nnan nan nan\n");
  {
    // binary_compressed: sizes, then one LZF literal run (control byte = length - 1) of the fields x.. y.. z..
    const float fields[6] = {0.0f, 0.5f, 0.0f, 0.0f, 1.0f, 1.0f};
    std::string data(1, static_cast<char>(sizeof(fields) - 1));
    data.append(reinterpret_cast<const char*>(fields), sizeof(fields));
    const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(data.size()), sizeof(fields)};
    Put(out / "pcd/lzf.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                             "POINTS 2\nDATA binary_compressed\n" +
                                 std::string(reinterpret_cast<const char*>(sizes), sizeof(sizes)) + data);
  }
  io::WritePcd(tmp / "c.pcd", cloud);
  Put(out / "pcd/written.pcd", Slurp(tmp / "c.pcd"));
  io::WritePointCloudPly(tmp / "c.ply", cloud);
  Put(out / "ply_cloud/binary.ply", Slurp(tmp / "c.ply"));
  Put(out / "ply_cloud/ascii.ply",
      "ply\r\nformat ascii 1.0\r\nelement vertex 2\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
      "end_header\r\n0 0 1\r\n1 0 1\r\n");
  io::WriteLas(tmp / "c.las", cloud);
  Put(out / "las/format2.las", Slurp(tmp / "c.las"));
  PointCloud plain = cloud;
  plain.colors.clear();
  io::WriteLas(tmp / "p.las", plain);
  Put(out / "las/format0.las", Slurp(tmp / "p.las"));
  Put(out / "laz/not_compressed.laz", Slurp(tmp / "p.las"));  // real LAZ seeds come from VOXFUSE_DATA_DIR

  // Meshes: a tetrahedron in each format.
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  io::WriteMeshPly(mesh, tmp / "m.ply");
  Put(out / "mesh_ply/binary.ply", Slurp(tmp / "m.ply"));
  Put(out / "mesh_obj/tetra.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1/1 2/2 4/3\nf 1//1 4//1 3//1\nf -3 -2 -1\n");
  Put(out / "mesh_stl/ascii.stl",
      "solid t\nfacet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\n"
      "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid t\n");
  std::string stl(80, ' ');
  const std::uint32_t facets = 1;
  stl.append(reinterpret_cast<const char*>(&facets), 4);
  const float facet[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0};
  stl.append(reinterpret_cast<const char*>(facet), sizeof(facet));
  stl.append(2, '\0');
  Put(out / "mesh_stl/binary.stl", stl);

  // Lidar: one scan, and a log of it with its pose and calibration.
  io::WriteKittiScan(tmp / "s.bin", cloud);
  const std::string scan = Slurp(tmp / "s.bin");
  Put(out / "kitti_scan/scan.bin", scan);
  const std::string sep = "\n--voxfuse-file--\n";
  const std::string pose12 = "1 0 0 0.5 0 1 0 0 0 0 1 0\n";
  Put(out / "kitti_log/log.txt",
      pose12 + sep + "P0: 718.9 0 607.2 0 0 718.9 185.2 0 0 0 1 0\nTr: 0 -1 0 0 0 0 -1 0 1 0 0 0\n" + sep + scan);

  // Trajectories: the first byte picks TUM (0), KITTI (1) or a 4x4 matrix (2).
  Put(out / "trajectory/tum.txt", std::string(1, '\0') + "# t x y z qx qy qz qw\n0.0 0 0 0 0 0 0 1\n0.1 0.1 0 0 0 0 0.0499792 0.9987503\n");
  Put(out / "trajectory/kitti.txt", std::string(1, '\1') + pose12 + pose12);
  Put(out / "trajectory/matrix.txt", std::string(1, '\2') + "1 0 0 0\n0 1 0 0\n0 0 1 2\n0 0 0 1\n");

  // IMU: a few EuRoC rows at 200 Hz.
  io::ImuLog imu;
  imu.samples.resize(6, 6);
  for (int i = 0; i < 6; ++i) {
    imu.timestamps_ns.push_back(1403715273262142976LL + 5000000LL * i);
    imu.samples.row(i) << 0.01 * i, -0.02, 0.03, 9.81, 0.1, -0.1 * i;
  }
  io::WriteEurocImuCsv(tmp / "imu.csv", imu);
  Put(out / "imu_csv/imu.csv", Slurp(tmp / "imu.csv"));

  // Depth: one 16-bit PNG, and the 7-Scenes and TUM logs around it.
  const DepthImage depth = SmallDepth();
  io::WriteDepthPng16(tmp / "d.png", depth, 1000.0);
  const std::string png = Slurp(tmp / "d.png");
  Put(out / "depth_png/frame.png", png);
  Put(out / "sevenscenes_log/log.txt", "4 0 4\n0 4 3\n0 0 1\n" + sep + "1000\n" + sep +
                                           "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n" + sep + png);
  Put(out / "tum_log/log.txt", "# depth\n1.0 depth/1.png\n" + sep + "1.0 0 0 0 0 0 0 1\n" + sep + "4 4 4 3\n" + sep + png);

  // A map: a few voxels of a small volume.
  VolumeConfig config;
  config.voxel_size_m = 0.1;
  config.truncation_m = 0.3;
  Volume volume(config);
  for (int i = 0; i < 4; ++i) volume.SetVoxel(openvdb::Coord(i, 0, 1), 0.05f * i - 0.1f, 1.0f + i);
  io::SaveVolume(volume, tmp / "map.vdb");
  Put(out / "vdb/map.vdb", Slurp(tmp / "map.vdb"));

  // The argument parser: arguments separated by NUL bytes.
  const std::string args[] = {"--voxel", "0.05", "--trunc", "0.2", "--threads", "2", "--class", "2", "--json", "log"};
  std::string joined;
  for (const auto& a : args) joined += a + std::string(1, '\0');
  Put(out / "cli_args/fuse.txt", joined);

  fs::remove_all(tmp);
  std::cout << "make_seeds: wrote " << out << "\n";
  return 0;
}
