// The bad-input matrix (issue #15): every command against missing, empty, truncated, wrong-format, NaN-filled,
// absurdly large, unreadable and directory inputs, and against absurd parameters. Every case must end with exit
// status 1 or 2 (never a signal, never a hang) and a message naming the file or the flag, stay under 1 GB, leave
// no partial output, and leave an existing map at the output path unchanged. Some cases may also be accepted
// (a text file cut at a line end is still a valid file); those must then exit 0. The matrix is printed and
// written to bad_input_matrix.md in the test's folder.
#include "cli_run.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace voxfuse::test {
namespace {

namespace fs = std::filesystem;

constexpr int kTimeoutSeconds = 60;          // the slowest valid run here takes a few seconds
constexpr long kMaxRssKb = 1024L * 1024L;    // 1 GB

std::string Slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void Put(const fs::path& file, const std::string& bytes) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
}

struct Outcome {
  int exit_code = -1;  ///< -1 after a signal or a timeout
  int signal = 0;
  bool timed_out = false;
  long max_rss_kb = 0;
  double seconds = 0.0;
  std::string output;
};

// fork + exec (no shell) so wait4 reports this run's own peak memory; killed after kTimeoutSeconds.
Outcome Run(const std::vector<std::string>& args) {
  Outcome outcome;
  int fds[2];
  if (pipe(fds) != 0) return outcome;
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], 1);
    dup2(fds[1], 2);
    close(fds[0]);
    close(fds[1]);
    std::vector<char*> argv;
    std::string program = VOXFUSE_CLI;
    argv.push_back(program.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(program.c_str(), argv.data());
    _exit(127);
  }
  close(fds[1]);
  char buffer[4096];
  for (;;) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed > kTimeoutSeconds) {
      kill(pid, SIGKILL);
      outcome.timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const ssize_t n = read(fds[0], buffer, sizeof(buffer));
    if (n <= 0) break;
    outcome.output.append(buffer, static_cast<size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  outcome.max_rss_kb = usage.ru_maxrss;
  if (WIFEXITED(status)) outcome.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) outcome.signal = WTERMSIG(status);
  return outcome;
}

// Valid inputs for every command, made once by the CLI itself.
struct Inputs {
  fs::path dir, depth_log, kitti_log, map, mesh, las, ply, pcd, tum_gt, tum_est, imu, image, stereo_clip;
};

const Inputs& ValidInputs() {
  static const Inputs inputs = [] {
    Inputs in;
    in.dir = fs::temp_directory_path() / "voxfuse_test_bad_input";
    fs::remove_all(in.dir);
    fs::create_directories(in.dir);
    in.depth_log = in.dir / "engine";
    in.kitti_log = in.dir / "terrain";
    EXPECT_EQ(Run({"simulate", "engine", "--frames", "2", "--out", in.depth_log.string()}).exit_code, 0);
    EXPECT_EQ(Run({"simulate", "terrain", "--frames", "2", "--out", in.kitti_log.string()}).exit_code, 0);
    const auto fused = in.dir / "fused";
    EXPECT_EQ(Run({"fuse", "--depth-log", in.depth_log.string(), "--voxel", "0.04", "--out", fused.string()}).exit_code,
              0);
    in.map = in.dir / "map.vdb";
    in.mesh = in.dir / "mesh.ply";
    fs::copy_file(fused / "map.vdb", in.map);
    fs::copy_file(fused / "mesh.ply", in.mesh);
    in.image = in.dir / "image.png";  // an 8-bit RGB PNG: both images of a (trivially rectified) pair
    fs::copy_file(fused / "preview.png", in.image);
    // A two-frame KITTI-layout stereo clip (left/, right/, calib.txt of rectified cameras, times.txt).
    in.stereo_clip = in.dir / "stereo_clip";
    for (const char* side : {"left", "right"}) {
      fs::create_directories(in.stereo_clip / side);
      for (const char* frame : {"000000.png", "000001.png"}) fs::copy_file(in.image, in.stereo_clip / side / frame);
    }
    Put(in.stereo_clip / "calib.txt", "P0: 300 0 80 0 0 300 60 0 0 0 1 0\nP1: 300 0 80 -150 0 300 60 0 0 0 1 0\n");
    Put(in.stereo_clip / "times.txt", "0.0\n0.1\n");
    const auto scan = in.kitti_log / "velodyne" / "000000.bin";
    for (const char* ext : {".las", ".ply", ".pcd"})
      EXPECT_EQ(Run({"convert", "--in", scan.string(), "--out", (in.dir / (std::string("cloud") + ext)).string()})
                    .exit_code,
                0);
    in.las = in.dir / "cloud.las";
    in.ply = in.dir / "cloud.ply";
    in.pcd = in.dir / "cloud.pcd";
    std::ostringstream gt, est;
    gt << "# timestamp tx ty tz qx qy qz qw\n";
    for (int i = 0; i < 40; ++i) {
      gt << i * 0.1 << " " << 0.05 * i << " 0 0 0 0 0 1\n";
      est << i * 0.1 << " " << 0.05 * i + 0.002 * std::sin(i) << " 0.001 0 0 0 0 1\n";
    }
    in.tum_gt = in.dir / "gt.txt";
    in.tum_est = in.dir / "est.txt";
    Put(in.tum_gt, gt.str());
    Put(in.tum_est, est.str());
    std::ostringstream imu;
    imu << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
           "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    for (int i = 0; i < 600; ++i)
      imu << 1403715273262142976LL + 5000000LL * i << "," << 0.01 * std::sin(0.3 * i) << "," << 0.02 * std::cos(0.7 * i)
          << "," << 0.005 * std::sin(1.1 * i) << "," << 0.1 * std::sin(0.5 * i) << "," << 0.05 * std::cos(0.9 * i) << ","
          << 9.81 + 0.1 * std::sin(1.3 * i) << "\n";
    in.imu = in.dir / "imu.csv";
    Put(in.imu, imu.str());
    return in;
  }();
  return inputs;
}

// One command of the matrix: its arguments with {IN} (the input under test) and {OUT} (an output folder), the
// kind of its input, and the file a failed run must leave untouched in {OUT} (empty: the command writes none).
struct Command {
  std::string name;
  std::vector<std::string> args;
  std::string kind;  ///< "dir:depth", "dir:kitti", "dir:stereo" (a KITTI stereo clip), or a file extension
  fs::path valid;
  std::string kept;  ///< file name of an existing map in {OUT}, e.g. "map.vdb"
};

std::vector<Command> Commands(const Inputs& in) {
  const std::string sdir = in.dir.string();
  return {
      {"fuse depth", {"fuse", "--depth-log", "{IN}", "--voxel", "0.05", "--out", "{OUT}"}, "dir:depth", in.depth_log,
       "map.vdb"},
      {"fuse lidar", {"fuse", "--kitti", "{IN}", "--voxel", "0.4", "--out", "{OUT}"}, "dir:kitti", in.kitti_log,
       "map.vdb"},
      {"track", {"track", "--kitti", "{IN}", "--voxel", "0.4", "--trunc", "1.2", "--out", "{OUT}"}, "dir:kitti",
       in.kitti_log, "map.vdb"},
      {"dem las", {"dem", "--las", "{IN}", "--cell", "1", "--out", "{OUT}"}, ".las", in.las, "dem.vdb"},
      {"dem cloud", {"dem", "--cloud", "{IN}", "--cell", "1", "--out", "{OUT}"}, ".ply", in.ply, "dem.vdb"},
      {"dem map", {"dem", "--map", "{IN}", "--cell", "0.1", "--out", "{OUT}"}, ".vdb", in.map, "dem.vdb"},
      {"register", {"register", "--source", "{IN}", "--target", in.pcd.string(), "--source-voxel", "0.5"}, ".pcd",
       in.pcd, ""},
      {"detect", {"detect", "--scene", "{IN}", "--model", in.mesh.string()}, ".vdb", in.map, ""},
      {"info", {"info", "{IN}"}, ".vdb", in.map, ""},
      {"convert", {"convert", "--in", "{IN}", "--out", "{OUT}/out.ply"}, ".las", in.las, ""},
      {"eval-traj", {"eval-traj", "--est", "{IN}", "--gt", in.tum_gt.string()}, ".txt", in.tum_est, ""},
      {"imu-outliers",
       {"imu-outliers", "--train", "{IN}", "--test", in.imu.string(), "--method", "gmm", "--window", "100", "--out",
        "{OUT}"},
       ".csv", in.imu, ""},
      {"disparity",
       {"disparity", "--left", "{IN}", "--right", in.image.string(), "--max-disparity", "16", "--out", "{OUT}/d.png"},
       ".png", in.image, ""},
      {"stereo",
       {"stereo", "--kitti", "{IN}", "--voxel", "0.1", "--max-disparity", "16", "--out", "{OUT}"}, "dir:stereo",
       in.stereo_clip, "map.vdb"},
  };
}

// Expected outcome of a case: kRefused (exit 1 or 2, the message names the input) or kEither (also exit 0).
enum class Expect { kRefused, kEither };

struct Case {
  std::string name;
  // Makes the bad input for `command` at `at` (a path with the command's extension, or a folder); returns false
  // when the case does not apply to this kind of input.
  std::function<bool(const Command& command, const fs::path& at)> make;
  std::function<Expect(const Command& command)> expect;
};

bool IsDir(const Command& c) { return c.kind.rfind("dir:", 0) == 0; }
bool IsText(const Command& c) { return c.kind == ".txt" || c.kind == ".csv"; }
// Commands whose --out names a file, not a folder: the file name they write under {OUT}.
std::string OutFileName(const Command& c) {
  if (c.name == "convert") return "out.ply";
  if (c.name == "disparity") return "d.png";
  return "";
}

// The file of a log folder that the file-level cases damage: a depth PNG, or a lidar scan.
fs::path LogFile(const Command& c, const fs::path& dir) {
  if (c.kind == "dir:stereo") return dir / "left" / "000000.png";
  return c.kind == "dir:depth" ? dir / "frames" / "frame-000000.depth.png" : dir / "velodyne" / "000000.bin";
}

// Copies the valid input to `at` and returns the file the case should damage.
fs::path CopyValid(const Command& c, const fs::path& at) {
  if (IsDir(c)) {
    fs::copy(c.valid, at, fs::copy_options::recursive);
    return LogFile(c, at);
  }
  fs::copy_file(c.valid, at);
  return at;
}

std::string Truncate(const std::string& bytes, size_t keep) { return bytes.substr(0, std::min(keep, bytes.size())); }

std::string ReplaceFirstNumberLines(const std::string& text) {
  // Every data line's second field becomes nan (header and comment lines stay).
  std::istringstream in(text);
  std::ostringstream out;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') {
      const char sep = line.find(',') != std::string::npos ? ',' : ' ';
      const auto a = line.find(sep);
      const auto b = a == std::string::npos ? std::string::npos : line.find(sep, a + 1);
      if (b != std::string::npos) line = line.substr(0, a + 1) + "nan" + line.substr(b);
    }
    out << line << "\n";
  }
  return out.str();
}

std::string PngClaiming(std::uint32_t width, std::uint32_t height, const std::string& png) {
  // IHDR's width and height (big-endian at bytes 16 and 20); the rest of the image stays as it was.
  std::string bytes = png;
  for (int i = 0; i < 4; ++i) {
    bytes[16 + i] = static_cast<char>((width >> (24 - 8 * i)) & 0xFF);
    bytes[20 + i] = static_cast<char>((height >> (24 - 8 * i)) & 0xFF);
  }
  return bytes;
}

std::vector<Case> Cases(const Inputs& in) {
  auto refused = [](const Command&) { return Expect::kRefused; };
  std::vector<Case> cases;
  cases.push_back({"missing", [](const Command&, const fs::path&) { return true; }, refused});
  cases.push_back({"empty",
                   [](const Command& c, const fs::path& at) {
                     if (IsDir(c))
                       fs::create_directories(at);
                     else
                       Put(at, "");
                     return true;
                   },
                   refused});
  for (const auto& [label, fraction] : std::vector<std::pair<std::string, double>>{
           {"truncated 10 B", -10.0}, {"truncated half", 0.5}, {"truncated 1 B short", -1.0}}) {
    const double f = fraction;
    cases.push_back({label,
                     [f](const Command& c, const fs::path& at) {
                       const fs::path file = CopyValid(c, at);
                       const std::string bytes = Slurp(file);
                       const size_t keep = f == -10.0 ? 10 : f == -1.0 ? bytes.size() - 1 : bytes.size() / 2;
                       Put(file, Truncate(bytes, keep));
                       return true;
                     },
                     [f](const Command& c) {
                       // A text file cut anywhere may still parse; a scan cut to whole points is a smaller scan.
                       if (IsText(c) && f != -10.0) return Expect::kEither;
                       if (c.kind == "dir:kitti" && f == 0.5) return Expect::kEither;
                       return Expect::kRefused;
                     }});
  }
  cases.push_back({"wrong format",
                   [&in](const Command& c, const fs::path& at) {
                     const fs::path file = CopyValid(c, at);
                     // Another format's bytes under this one's name: a PCD for depth logs and images, a PNG
                     // otherwise.
                     const bool png_like = c.kind == "dir:depth" || c.kind == ".png" || c.kind == "dir:stereo";
                     Put(file, Slurp(png_like ? in.pcd : in.depth_log / "frames" / "frame-000000.depth.png"));
                     return true;
                   },
                   [](const Command& c) { return c.kind == "dir:kitti" ? Expect::kEither : Expect::kRefused; }});
  cases.push_back({"NaN values",
                   [](const Command& c, const fs::path& at) {
                     // Integer records, sealed maps, 8-bit pixels: no value can be NaN.
                     if (c.kind == ".las" || c.kind == ".vdb" || c.kind == ".png") return false;
                     if (c.kind == "dir:depth") {
                       CopyValid(c, at);
                       for (const auto& e : fs::directory_iterator(at / "frames"))
                         if (e.path().string().find(".pose.txt") != std::string::npos)
                           Put(e.path(), "nan 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
                       return true;
                     }
                     if (c.kind == "dir:kitti") {
                       CopyValid(c, at);
                       Put(at / "poses.txt", "nan 0 0 0 0 1 0 0 0 0 1 0\nnan 0 0 0 0 1 0 0 0 0 1 0\n");
                       return true;
                     }
                     if (c.kind == "dir:stereo") {
                       CopyValid(c, at);
                       Put(at / "calib.txt", "P0: nan 0 80 0 0 300 60 0 0 0 1 0\nP1: 300 0 80 -150 0 300 60 0 0 0 1 0\n");
                       return true;
                     }
                     if (IsText(c)) {
                       Put(at, ReplaceFirstNumberLines(Slurp(c.valid)));
                       return true;
                     }
                     // Clouds: every coordinate NaN (an ASCII PLY / PCD of the same point count).
                     std::ostringstream s;
                     const int n = 100;
                     if (c.kind == ".ply")
                       s << "ply\nformat ascii 1.0\nelement vertex " << n
                         << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
                     else
                       s << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << n
                         << "\nHEIGHT 1\nPOINTS " << n << "\nDATA ascii\n";
                     for (int i = 0; i < n; ++i) s << "nan nan nan\n";
                     Put(at, s.str());
                     return true;
                   },
                   refused});
  cases.push_back({"header claims 10^12",
                   [&in](const Command& c, const fs::path& at) {
                     if (c.kind == "dir:depth" || c.kind == ".png" || c.kind == "dir:stereo") {
                       const fs::path file = CopyValid(c, at);
                       Put(file, PngClaiming(1000000, 1000000, Slurp(file)));
                       return true;
                     }
                     if (c.kind == ".pcd") {
                       Put(at, "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000000000\n"
                               "HEIGHT 1\nPOINTS 1000000000000\nDATA binary\n" + std::string(120, '\0'));
                       return true;
                     }
                     if (c.kind == ".ply") {
                       Put(at, "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
                               "property float y\nproperty float z\nend_header\n" + std::string(120, '\0'));
                       return true;
                     }
                     if (c.kind == ".las") {
                       std::string bytes = Slurp(in.las);
                       const std::uint32_t count = 0xFFFFFFFFu;  // legacy point count (LAS 1.2, byte 107)
                       std::memcpy(&bytes[107], &count, 4);
                       Put(at, bytes);
                       return true;
                     }
                     return false;
                   },
                   refused});
  cases.push_back({"a folder",
                   [](const Command& c, const fs::path& at) {
                     if (IsDir(c)) {
                       Put(at, "a file where a folder belongs\n");  // the reverse: a file for a log folder
                     } else {
                       fs::create_directories(at);
                     }
                     return true;
                   },
                   refused});
  cases.push_back({"unreadable",
                   [](const Command& c, const fs::path& at) {
                     if (geteuid() == 0) return false;  // root reads every file: nothing to test
                     const fs::path file = CopyValid(c, at);
                     chmod(file.c_str(), 0);
                     return true;
                   },
                   refused});
  return cases;
}

std::string Substitute(const std::string& arg, const fs::path& in, const fs::path& out) {
  std::string s = arg;
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"{IN}", in.string()}, {"{OUT}", out.string()}}) {
    const auto at = s.find(key);
    if (at != std::string::npos) s.replace(at, key.size(), value);
  }
  return s;
}

// Files under `dir` other than `kept`.
std::vector<std::string> StrayFiles(const fs::path& dir, const std::string& kept) {
  std::vector<std::string> stray;
  if (!fs::is_directory(dir)) return stray;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != kept) stray.push_back(e.path().filename().string());
  return stray;
}

struct Cell {
  std::string mark;     ///< "refused", "accepted" or "n/a"
  std::string failure;  ///< empty when the case passed
  double seconds = 0.0;
};

// Runs one command on one bad input and checks the rules of the matrix.
Cell Check(const std::vector<std::string>& args, const std::string& names, Expect expect, const fs::path& out,
           const std::string& kept, const std::string& kept_bytes) {
  const Outcome o = Run(args);
  std::ostringstream why;
  if (o.timed_out) why << "hang (killed after " << kTimeoutSeconds << " s); ";
  if (o.signal != 0) why << "signal " << o.signal << "; ";
  if (o.max_rss_kb > kMaxRssKb) why << "peak memory " << o.max_rss_kb / 1024 << " MB; ";
  const bool refused = o.exit_code == 1 || o.exit_code == 2;
  if (!o.timed_out && o.signal == 0) {
    if (!refused && !(expect == Expect::kEither && o.exit_code == 0)) why << "exit " << o.exit_code << "; ";
    if (refused && o.output.find(names) == std::string::npos) why << "message does not name '" << names << "'; ";
    if (refused && o.output.find("voxel_size_m") != std::string::npos) why << "message names an internal field; ";
  }
  if (refused && !kept.empty() && (!fs::exists(out / kept) || Slurp(out / kept) != kept_bytes))
    why << "existing " << kept << " changed; ";
  if (refused) {
    const auto stray = StrayFiles(out, kept);
    if (!stray.empty()) why << "partial output left: " << stray.front() << "; ";
  }
  Cell cell{refused ? "refused" : "accepted", why.str(), o.seconds};
  if (!cell.failure.empty()) cell.failure += "output: " + o.output.substr(0, 300);
  return cell;
}

TEST(CliBadInput, EveryCommandRefusesEveryBadInputCleanly) {
  const Inputs& in = ValidInputs();
  const auto commands = Commands(in);
  const auto cases = Cases(in);
  const std::string map_bytes = Slurp(in.map);

  // Rows: cases, then absurd parameters; columns: commands.
  std::vector<std::string> rows;
  std::map<std::pair<std::string, std::string>, Cell> cells;
  std::vector<std::string> failures;
  int n = 0;
  auto prepare_out = [&](const fs::path& out, const std::string& kept) {
    fs::remove_all(out);
    fs::create_directories(out);
    if (!kept.empty()) Put(out / kept, map_bytes);
  };
  for (const auto& c : cases) {
    rows.push_back(c.name);
    for (const auto& command : commands) {
      const fs::path work = in.dir / ("case" + std::to_string(n++));
      const std::string ext = IsDir(command) ? "" : command.kind;
      const fs::path at = work / ("input" + ext);
      fs::create_directories(work);
      if (!c.make(command, at)) {
        cells[{c.name, command.name}] = {"n/a", ""};
        continue;
      }
      const fs::path out = work / "out";
      prepare_out(out, command.kept);
      std::vector<std::string> args;
      for (const auto& a : command.args) args.push_back(Substitute(a, at, out));
      const Cell cell = Check(args, at.string(), c.expect(command), out, command.kept, map_bytes);
      cells[{c.name, command.name}] = cell;
      if (!cell.failure.empty()) failures.push_back(command.name + " / " + c.name + ": " + cell.failure);
      fs::remove_all(work);
    }
  }

  // Absurd parameters, each against the commands that take the flag (valid inputs otherwise).
  struct Param {
    std::string name, flag, value;
  };
  const std::vector<Param> params = {
      {"--voxel 0", "--voxel", "0"},         {"--voxel -1", "--voxel", "-1"},
      {"--voxel nan", "--voxel", "nan"},     {"--voxel 1e9", "--voxel", "1e9"},
      {"--cell 0", "--cell", "0"},           {"--cell 1e-6", "--cell", "1e-6"},
      {"--cell 1e-3 (raster 10^10)", "--cell", "1e-3"},
      {"--trunc < voxel", "--trunc", "0.01"}, {"--threads 100000", "--threads", "100000"},
      {"--max-disparity 0", "--max-disparity", "0"}, {"--max-disparity 10^6", "--max-disparity", "1000000"},
      {"unknown flag", "--no-such-flag", ""}, {"--out is a file", "--out", "{FILE}"}};
  for (const auto& p : params) {
    rows.push_back(p.name);
    for (const auto& command : commands) {
      const bool takes = std::find(command.args.begin(), command.args.end(), p.flag) != command.args.end();
      const bool generic = p.flag == "--no-such-flag" || p.flag == "--threads";
      const bool trunc_applies = p.flag == "--trunc" &&
                                 std::find(command.args.begin(), command.args.end(), "--voxel") != command.args.end();
      if (!(takes || generic || trunc_applies) || (p.flag == "--threads" && command.name == "info") ||
          (p.flag == "--threads" && command.name == "eval-traj") || (p.flag == "--threads" && command.name == "convert") ||
          (p.flag == "--threads" && command.name == "detect") || (p.flag == "--threads" && command.name == "imu-outliers")) {
        cells[{p.name, command.name}] = {"n/a", ""};
        continue;
      }
      const fs::path work = in.dir / ("case" + std::to_string(n++));
      const fs::path out = work / "out";
      prepare_out(out, command.kept);
      const fs::path file = work / "a_file";
      Put(file, "not a folder\n");
      std::vector<std::string> args;
      bool replaced = false;
      for (size_t i = 0; i < command.args.size(); ++i) {
        std::string a = Substitute(command.args[i], command.valid, out);
        if (command.args[i] == p.flag && i + 1 < command.args.size() && !p.value.empty()) {
          args.push_back(a);
          const std::string out_file = OutFileName(command);
          args.push_back(p.value == "{FILE}" ? file.string() + (out_file.empty() ? "" : "/" + out_file) : p.value);
          ++i;
          replaced = true;
          continue;
        }
        args.push_back(a);
      }
      if (!replaced) {
        args.push_back(p.flag);
        if (!p.value.empty()) args.push_back(p.value);
      }
      // An --out that is a file may be named by its path instead of the flag.
      const std::string names = p.flag == "--out" && !OutFileName(command).empty() ? file.string() : p.flag;
      // A 1e9 m voxel or 1 mm cells may also be a valid (if useless) run when the result stays within the
      // limits (a DEM of a small map); everything else must be refused.
      const Expect expect = (p.value == "1e9" || p.value == "1e-3") ? Expect::kEither : Expect::kRefused;
      const Cell cell = Check(args, names, expect, out, command.kept, map_bytes);
      cells[{p.name, command.name}] = cell;
      if (!cell.failure.empty()) failures.push_back(command.name + " / " + p.name + ": " + cell.failure);
      if (p.flag == "--out" && Slurp(file) != "not a folder\n") failures.push_back(command.name + ": --out file changed");
      fs::remove_all(work);
    }
  }

  // The matrix, as a Markdown table (also in the test's folder for the README).
  std::ostringstream table;
  table << "| case |";
  for (const auto& c : commands) table << " " << c.name << " |";
  table << "\n|---|";
  for (size_t i = 0; i < commands.size(); ++i) table << "---|";
  table << "\n";
  for (const auto& row : rows) {
    table << "| " << row << " |";
    for (const auto& c : commands) {
      const Cell& cell = cells[{row, c.name}];
      table << " " << (cell.failure.empty() ? cell.mark : "**FAIL**") << " |";
    }
    table << "\n";
  }
  std::cout << table.str();
  std::vector<std::pair<double, std::string>> slowest;
  for (const auto& [key, cell] : cells) slowest.emplace_back(cell.seconds, key.second + " / " + key.first);
  std::sort(slowest.rbegin(), slowest.rend());
  std::cout << "slowest cases:";
  for (size_t i = 0; i < std::min<size_t>(5, slowest.size()); ++i)
    std::cout << " " << slowest[i].second << " " << slowest[i].first << " s;";
  std::cout << "\n";
  Put(fs::current_path() / "bad_input_matrix.md", table.str());
  for (const auto& f : failures) ADD_FAILURE() << f;
  EXPECT_TRUE(failures.empty()) << failures.size() << " failing cells";
}

}  // namespace
}  // namespace voxfuse::test
