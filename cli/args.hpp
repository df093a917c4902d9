// A small, strict argument parser: --name value, --flag, positionals; unknown options are errors.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <filesystem>
#include <string>
#include <vector>

namespace voxfuse::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct OptionSpec {
  std::string name;  ///< without leading dashes
  std::string help;
  bool takes_value = true;
  bool repeatable = false;
  std::string default_value;  ///< shown in --help; empty = none
};

class Args {
 public:
  /// Parses `args`; throws UsageError on unknown options or missing values. `--help` sets help().
  Args(std::string usage, std::vector<OptionSpec> specs, const std::vector<std::string>& args,
       size_t max_positionals = 0);

  bool help() const { return help_; }
  std::string HelpText() const;

  bool Has(const std::string& name) const;
  std::string Get(const std::string& name) const;  ///< value, or the spec's default; UsageError if neither
  std::optional<std::string> Optional(const std::string& name) const;
  std::vector<std::string> All(const std::string& name) const;  ///< every value of a repeatable option
  double GetDouble(const std::string& name) const;
  /// A positive number, or UsageError naming the option.
  double GetPositive(const std::string& name) const;
  long GetInt(const std::string& name) const;
  const std::vector<std::string>& positionals() const { return positionals_; }

 private:
  const OptionSpec* Find(const std::string& name) const;
  std::string usage_;
  std::vector<OptionSpec> specs_;
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> positionals_;
  bool help_ = false;
};

/// Creates the output folder of option --`name` (and its parents) and checks it can be written, before a command
/// does any work. @throw UsageError when the path is a file; voxfuse::Error when it cannot be created or written.
void PrepareOutputDir(const std::filesystem::path& dir, const std::string& name = "out");

}  // namespace voxfuse::cli
