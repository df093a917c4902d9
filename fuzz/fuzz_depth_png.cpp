// Fuzz target: 16-bit depth PNGs.
#include "fuzz_input.hpp"

#include <voxfuse/io/image_io.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "frame.depth.png");
  return voxfuse::fuzz::Run([&] { voxfuse::io::ReadDepthPng(file, 1000.0); });
}
