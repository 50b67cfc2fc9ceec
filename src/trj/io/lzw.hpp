// The variable-width LZW compression of GIF (GIF89a specification, appendix F).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace trj {

/// GIF's variable-width LZW of `count` `indices` (each < 2^minCodeSize) with clear
/// code 2^minCodeSize, end code one above, codes up to 12 bits, a clear when the
/// table is full; packed least-significant bit first, not yet split into
/// sub-blocks. minCodeSize is 2..8; an index out of range or a minCodeSize outside
/// 2..8 is an internal error (TRJ_ASSERT).
std::string lzwEncode(const uint8_t* indices, size_t count, int minCodeSize);

}  // namespace trj
