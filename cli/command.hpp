// Subcommands register themselves (one cmd_<name>.cpp each), so adding one touches no shared file.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace voxfuse::cli {

struct Command {
  std::string name;
  std::string summary;                                           ///< one line for `voxfuse --help`
  std::function<int(const std::vector<std::string>& args)> run;  ///< args after the subcommand name
};

/// Call from a namespace-scope initialiser: `const bool kRegistered = RegisterCommand({...});`
bool RegisterCommand(Command command);
const std::vector<Command>& Commands();

}  // namespace voxfuse::cli
