// What `voxfuse stereo` and `voxfuse run` share: reading a KITTI / EuRoC clip, finding the shipped pipeline
// files, and running a pipeline over the clip with its outputs (poses, trajectory, map, mesh, fom.jsonl).
#pragma once

#include "args.hpp"

#include <voxfuse/stereo/pipeline.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace voxfuse::cli {

/// Folders searched for the shipped pipeline files, in order: $VOXFUSE_PIPELINES_DIR, the install's
/// share/voxfuse/pipelines next to the executable, the source tree's pipelines/.
std::vector<std::filesystem::path> PipelineFolders();
/// NAME (a shipped pipeline) or a path to a .yaml file. @throw UsageError naming NAME and listing the shipped ones.
std::filesystem::path ResolvePipeline(const std::string& name, const std::string& option);

struct StereoRunOptions {
  std::filesystem::path kitti, euroc;  ///< exactly one
  std::filesystem::path pipeline_file;
  std::vector<stereo::ParameterOverride> overrides;
  std::filesystem::path out;
  long frames = 0;   ///< at most this many (0 = all)
  int threads = 0;
  std::string disparity_offset = "auto";  ///< --disparity-offset: auto, file or pixels
  bool json = false;
};

/// The options `voxfuse stereo` and `voxfuse run` share: --kitti, --euroc, --out, --frames, --disparity-offset,
/// --threads, --json.
std::vector<OptionSpec> ClipOptionSpecs();
/// Reads those options into `options`. @throw UsageError unless exactly one clip is given and the numbers are valid.
void ReadClipOptions(const Args& args, StereoRunOptions& options);

/// Runs the pipeline over the clip, writes the outputs and prints the summary. Returns the exit code.
int RunStereoPipeline(const StereoRunOptions& options);

}  // namespace voxfuse::cli
