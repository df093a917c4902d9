// voxfuse: one executable, one subcommand per cmd_<name>.cpp.
#include "args.hpp"
#include "command.hpp"

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <iostream>

namespace voxfuse::cli {

namespace {
std::vector<Command>& Registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace

bool RegisterCommand(Command command) {
  Registry().push_back(std::move(command));
  return true;
}

const std::vector<Command>& Commands() {
  auto& commands = Registry();
  std::sort(commands.begin(), commands.end(), [](const Command& a, const Command& b) { return a.name < b.name; });
  return commands;
}

}  // namespace voxfuse::cli

int main(int argc, char** argv) {
  using namespace voxfuse::cli;
  const auto& commands = Commands();
  auto print_help = [&](std::ostream& out) {
    out << "usage: voxfuse <command> [options]   (voxfuse <command> --help for its options)\n\ncommands:\n";
    for (const auto& c : commands)
      out << "  " << c.name << std::string(c.name.size() < 12 ? 12 - c.name.size() : 1, ' ') << c.summary << "\n";
  };
  if (argc < 2) {
    print_help(std::cerr);
    return 2;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    print_help(std::cout);
    return 0;
  }
  auto it = std::find_if(commands.begin(), commands.end(), [&](const Command& c) { return c.name == name; });
  if (it == commands.end()) {
    std::cerr << "voxfuse: unknown command '" << name << "'\n";
    print_help(std::cerr);
    return 2;
  }
  try {
    return it->run(std::vector<std::string>(argv + 2, argv + argc));
  } catch (const UsageError& e) {
    std::cerr << "voxfuse " << name << ": " << e.what() << "\n(see voxfuse " << name << " --help)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "voxfuse " << name << ": error: " << e.what() << "\n";
    return 1;
  }
}
