// Layered-chunked LAZ (point formats 6-10): written next.
#include "laz_chunk.hpp"
namespace voxfuse::io::detail {
void DecodeLayeredChunk(const LazVlr&, LazBytes, size_t, unsigned char*) { throw LazCorrupt{"layered: todo"}; }
}
