#include "lzf.hpp"

namespace voxfuse::io::detail {

std::string LzfDecompress(const char* in, size_t size, size_t expected_size, std::string& error) {
  std::string out(expected_size, '\0');
  const auto* ip = reinterpret_cast<const unsigned char*>(in);
  const unsigned char* const in_end = ip + size;
  size_t op = 0;
  while (ip < in_end) {
    const unsigned int ctrl = *ip++;
    if (ctrl < 32) {
      const size_t run = ctrl + 1;
      if (ip + run > in_end) return error = "literal run past end of compressed data", std::string();
      if (op + run > expected_size) return error = "decompressed data longer than declared", std::string();
      for (size_t i = 0; i < run; ++i) out[op++] = static_cast<char>(*ip++);
    } else {
      size_t length = ctrl >> 5;
      if (ip >= in_end) return error = "back reference past end of compressed data", std::string();
      if (length == 7) {
        length += *ip++;
        if (ip >= in_end) return error = "back reference past end of compressed data", std::string();
      }
      const size_t distance = ((ctrl & 0x1fu) << 8) + *ip++ + 1;
      length += 2;
      if (distance > op) return error = "back reference before start of data", std::string();
      if (op + length > expected_size) return error = "decompressed data longer than declared", std::string();
      size_t ref = op - distance;
      for (size_t i = 0; i < length; ++i) out[op++] = out[ref++];  // byte-wise: overlapping copies repeat
    }
  }
  if (op != expected_size)
    return error = "decompressed " + std::to_string(op) + " bytes, header declares " + std::to_string(expected_size),
           std::string();
  return out;
}

}  // namespace voxfuse::io::detail
