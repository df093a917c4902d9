// Fuzz target: the CLI's argument parser and its typed getters (arguments are the input split at NUL bytes).
#include "args.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> argv(1);
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == 0)
      argv.emplace_back();
    else
      argv.back().push_back(static_cast<char>(data[i]));
  }
  using voxfuse::cli::OptionSpec;
  const std::vector<OptionSpec> specs = {
      {"voxel", "voxel size", true, false, "0.02"}, {"trunc", "truncation", true, false, ""},
      {"threads", "threads", true, false, "0"},     {"max-frames", "frames", true, false, ""},
      {"out", "folder", true, false, ""},           {"json", "json", false, false, ""},
      {"class", "classes", true, true, ""}};
  try {
    const voxfuse::cli::Args args("voxfuse fuse [options]", specs, argv, 2);
    args.HelpText();
    args.All("class");
    for (const auto& name : {"voxel", "trunc", "max-frames"}) {
      try {
        if (args.Has(name)) args.GetPositive(name);
      } catch (const voxfuse::cli::UsageError&) {
      }
    }
    if (args.Has("threads")) args.GetInt("threads");
    if (args.Has("voxel")) args.GetDouble("voxel");
  } catch (const voxfuse::cli::UsageError&) {
  } catch (const voxfuse::Error&) {
  }
  return 0;
}
