// A progress bar on stderr, only when stderr is a terminal and CI is not set.
#pragma once

#include <chrono>
#include <string>

namespace voxfuse::cli {

class ProgressBar {
 public:
  ProgressBar(std::string label, size_t total);
  ~ProgressBar();
  void Update(size_t done);
  void Finish();
  bool enabled() const { return enabled_; }

 private:
  std::string label_;
  size_t total_;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace voxfuse::cli
