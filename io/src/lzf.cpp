#include "lzf.hpp"

#include <cstring>

namespace voxfuse::io::detail {

bool LzfDecompress(const char* in, size_t size, char* out, size_t expected_size, std::string& error) {
  const auto* ip = reinterpret_cast<const unsigned char*>(in);
  const unsigned char* const in_end = ip + size;
  size_t op = 0;
  while (ip < in_end) {
    const unsigned int ctrl = *ip++;
    if (ctrl < 32) {
      const size_t run = ctrl + 1;
      if (ip + run > in_end) return error = "literal run past end of compressed data", false;
      if (op + run > expected_size) return error = "decompressed data longer than declared", false;
      std::memcpy(out + op, ip, run);
      op += run;
      ip += run;
    } else {
      size_t length = ctrl >> 5;
      if (ip >= in_end) return error = "back reference past end of compressed data", false;
      if (length == 7) {
        length += *ip++;
        if (ip >= in_end) return error = "back reference past end of compressed data", false;
      }
      const size_t distance = ((ctrl & 0x1fu) << 8) + *ip++ + 1;
      length += 2;
      if (distance > op) return error = "back reference before start of data", false;
      if (op + length > expected_size) return error = "decompressed data longer than declared", false;
      size_t ref = op - distance;
      if (distance >= length) {
        std::memcpy(out + op, out + ref, length);  // source and destination do not overlap
        op += length;
      } else {
        for (size_t i = 0; i < length; ++i) out[op++] = out[ref++];  // byte-wise: overlapping copies repeat
      }
    }
  }
  if (op != expected_size)
    return error = "decompressed " + std::to_string(op) + " bytes, header declares " + std::to_string(expected_size),
           false;
  return true;
}

}  // namespace voxfuse::io::detail
