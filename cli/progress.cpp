#include "progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace voxfuse::cli {

ProgressBar::ProgressBar(std::string label, size_t total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()) {
  const char* ci = std::getenv("CI");
  enabled_ = isatty(STDERR_FILENO) && !(ci && *ci) && total_ > 0;
}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(size_t done) {
  if (!enabled_ || finished_) return;
  const double fraction = total_ ? static_cast<double>(done) / total_ : 1.0;
  const int width = 30;
  const int filled = static_cast<int>(fraction * width);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double eta = done ? seconds / done * (total_ - done) : 0.0;
  std::fprintf(stderr, "\r%s [%.*s%*s] %zu/%zu  %.1fs, eta %.1fs ", label_.c_str(), filled,
               "##############################", width - filled, "", done, total_, seconds, eta);
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  if (!enabled_ || finished_) return;
  Update(total_);
  finished_ = true;
  std::fprintf(stderr, "\n");
}

}  // namespace voxfuse::cli
