// Runs the voxfuse executable (VOXFUSE_CLI, set by test/cli/CMakeLists.txt) for the CLI tests.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <regex>
#include <string>

#include <sys/wait.h>

namespace voxfuse::test {

struct RunResult {
  int exit_code = -1;  ///< -1 when the process did not exit normally (a signal)
  std::string output;  ///< stdout and stderr together
};

/// `voxfuse ARGUMENTS` through the shell, with stderr merged into the output.
inline RunResult RunCli(const std::string& arguments) {
  const std::string command = std::string(VOXFUSE_CLI) + " " + arguments + " 2>&1";
  RunResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

/// The number after "key": in a one-line JSON object (a test failure, and -1, when absent).
inline double JsonField(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\": ([-0-9.eE+]+)"))) {
    ADD_FAILURE() << "no numeric field " << key << " in " << json;
    return -1;
  }
  return std::stod(m[1]);
}

}  // namespace voxfuse::test
