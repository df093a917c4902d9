// voxfuse run FILE --kitti DIR | --euroc DIR --out DIR: runs a pipeline file (pipelines/*.yaml) over a clip.
#include "args.hpp"
#include "command.hpp"
#include "stereo_run.hpp"

#include <iostream>

namespace voxfuse::cli {
namespace {

int Run(const std::vector<std::string>& raw) {
  std::vector<OptionSpec> specs = ClipOptionSpecs();
  specs.push_back({"set", "override a parameter: SECTION is map, motion_model or a stage's name (repeatable)", true,
                   true, ""});
  Args args("voxfuse run FILE (--kitti DIR | --euroc DIR) --out DIR [--frames N] [--threads N]\n"
            "             [--set SECTION.KEY=VALUE]... [--json]",
            specs, raw, 1);
  if (args.help()) {
    std::cout << "Runs a stereo pipeline file over a clip of stereo pairs. FILE is a pipeline file (YAML: its stages,\n"
                 "the implementation of each and their parameters; the shipped ones are in pipelines/, and a shipped\n"
                 "pipeline's name works too). Writes poses.txt (KITTI, row 0 = identity, left camera to world),\n"
                 "trajectory.txt (TUM), map.vdb, mesh.ply and fom.jsonl (per frame: each stage's figures of merit).\n\n"
              << args.HelpText();
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("give one pipeline FILE");
  StereoRunOptions options;
  ReadClipOptions(args, options);
  options.pipeline_file = ResolvePipeline(args.positionals().front(), "FILE");
  for (const std::string& s : args.All("set")) {
    const size_t dot = s.find('.'), eq = s.find('=');
    if (dot == std::string::npos || eq == std::string::npos || dot == 0 || eq < dot + 2)
      throw UsageError("--set '" + s + "': expected SECTION.KEY=VALUE");
    options.overrides.push_back({s.substr(0, dot), s.substr(dot + 1, eq - dot - 1), s.substr(eq + 1)});
  }
  return RunStereoPipeline(options);
}

const bool kRegistered = RegisterCommand({"run", "run a pipeline file (pipelines/*.yaml) over a KITTI or EuRoC clip", Run});

}  // namespace
}  // namespace voxfuse::cli
