#include "args.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace voxfuse::cli {

Args::Args(std::string usage, std::vector<OptionSpec> specs, const std::vector<std::string>& args,
           size_t max_positionals)
    : usage_(std::move(usage)), specs_(std::move(specs)) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      help_ = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0 || arg.size() == 2) {
      if (positionals_.size() >= max_positionals) throw UsageError("unexpected argument '" + arg + "'");
      positionals_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::optional<std::string> inline_value;
    if (auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const OptionSpec* spec = Find(name);
    if (!spec) throw UsageError("unknown option --" + name);
    if (!spec->repeatable && values_.count(name)) throw UsageError("option --" + name + " given twice");
    if (!spec->takes_value) {
      if (inline_value) throw UsageError("option --" + name + " takes no value");
      values_[name].push_back("1");
      continue;
    }
    if (inline_value) {
      values_[name].push_back(*inline_value);
    } else {
      if (i + 1 >= args.size()) throw UsageError("option --" + name + " needs a value");
      values_[name].push_back(args[++i]);
    }
  }
}

const OptionSpec* Args::Find(const std::string& name) const {
  for (const auto& spec : specs_)
    if (spec.name == name) return &spec;
  return nullptr;
}

std::string Args::HelpText() const {
  std::ostringstream out;
  out << "usage: " << usage_ << "\n\noptions:\n";
  for (const auto& spec : specs_) {
    std::string left = "  --" + spec.name + (spec.takes_value ? " VALUE" : "");
    out << left << std::string(left.size() < 28 ? 28 - left.size() : 1, ' ') << spec.help;
    if (!spec.default_value.empty()) out << " (default " << spec.default_value << ")";
    out << "\n";
  }
  out << "  --help                    show this help\n";
  return out.str();
}

bool Args::Has(const std::string& name) const { return values_.count(name) > 0; }

std::optional<std::string> Args::Optional(const std::string& name) const {
  if (auto it = values_.find(name); it != values_.end()) return it->second.back();
  if (const OptionSpec* spec = Find(name); spec && !spec->default_value.empty()) return spec->default_value;
  return std::nullopt;
}

std::string Args::Get(const std::string& name) const {
  if (auto value = Optional(name)) return *value;
  throw UsageError("missing required option --" + name);
}

std::vector<std::string> Args::All(const std::string& name) const {
  if (auto it = values_.find(name); it != values_.end()) return it->second;
  return {};
}

double Args::GetDouble(const std::string& name) const {
  const std::string text = Get(name);
  try {
    size_t used = 0;
    double value = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(value)) throw std::invalid_argument(text);
    return value;
  } catch (const std::exception&) {
    throw UsageError("option --" + name + " expects a number, got '" + text + "'");
  }
}

double Args::GetPositive(const std::string& name) const {
  double value = GetDouble(name);
  if (!(value > 0)) throw UsageError("option --" + name + " must be positive, got " + Get(name));
  return value;
}

long Args::GetInt(const std::string& name) const {
  const std::string text = Get(name);
  long value = 0;
  try {
    size_t used = 0;
    value = std::stol(text, &used);
    if (used != text.size()) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    throw UsageError("option --" + name + " expects an integer, got '" + text + "'");
  }
  // Every command's --threads: checked here, before any work, with the flag's name.
  if (name == "threads" && (value < 0 || value > kMaxThreads))
    throw UsageError("option --threads must be in 0.." + std::to_string(kMaxThreads) + " (0 = all cores), got " + text);
  return value;
}

void PrepareOutputDir(const std::filesystem::path& dir, const std::string& name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw UsageError("option --" + name + " " + dir.string() + " is a file, not a folder");
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the output folder (" + ec.message() + ")");
  // A probe file: permissions alone do not tell (root ignores them, read-only mounts ignore them).
  const fs::path probe = dir / (".voxfuse_write_probe_" + std::to_string(::getpid()));
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  if (!f) throw Error(dir.string() + ": the output folder is not writable");
  std::fclose(f);
  fs::remove(probe, ec);
}

}  // namespace voxfuse::cli
