// Internal: LZF decompression (the liblzf format PCL uses for PCD binary_compressed).
#pragma once

#include <cstddef>
#include <string>

namespace voxfuse::io::detail {

/// Decompresses `size` bytes at `in` into exactly `expected_size` bytes.
/// Format (liblzf, Marc Lehmann): a control byte c; c < 32: copy c + 1 literal bytes; otherwise a back reference
/// of length (c >> 5) + 2 (if c >> 5 == 7 a following byte adds to the length) at distance
/// ((c & 31) << 8) + next byte + 1 behind the output cursor (may overlap the bytes being written).
/// Writes into `out` (room for `expected_size` bytes, need not be initialised). Returns false and sets `error`
/// on corrupt input (out-of-range reference, overrun, wrong size).
bool LzfDecompress(const char* in, size_t size, char* out, size_t expected_size, std::string& error);

}  // namespace voxfuse::io::detail
