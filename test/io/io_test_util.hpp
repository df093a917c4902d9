// Shared helpers for the io tests: write raw bytes, assert an error names the file.
#pragma once

#include <voxfuse/core/error.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace voxfuse::test {

inline void WriteBytes(const std::filesystem::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string ReadBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Runs `f`, expects voxfuse::Error whose message names `file` and contains `fragment`.
template <typename F>
void ExpectErrorNaming(F&& f, const std::filesystem::path& file, const std::string& fragment = "") {
  try {
    f();
    ADD_FAILURE() << "expected voxfuse::Error for " << file;
  } catch (const voxfuse::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(file.string()), std::string::npos) << "message does not name the file: " << message;
    if (!fragment.empty()) {
      EXPECT_NE(message.find(fragment), std::string::npos) << "message lacks '" << fragment << "': " << message;
    }
  }
}

}  // namespace voxfuse::test
