#include "trj/io/lzw.hpp"

#include <algorithm>
#include <vector>

#include "trj/core/error.hpp"

namespace trj {

namespace {
class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  void put(uint32_t code, int width) {
    acc_ |= uint64_t(code) << nbits_;
    nbits_ += width;
    while (nbits_ >= 8) {
      out_.push_back(char(acc_ & 255));
      acc_ >>= 8;
      nbits_ -= 8;
    }
  }
  void flush() {
    if (nbits_ > 0) out_.push_back(char(acc_ & 255));
    acc_ = 0;
    nbits_ = 0;
  }

 private:
  std::string& out_;
  uint64_t acc_ = 0;
  int nbits_ = 0;
};
}  // namespace

std::string lzwEncode(const uint8_t* idx, size_t n, int minCodeSize) {
  TRJ_ASSERT(minCodeSize >= 2 && minCodeSize <= 8, "LZW minimum code size must be 2..8");
  const uint32_t clear = 1u << minCodeSize, eoi = clear + 1;
  // Open-addressing table from (prefix code, next index) to code; 8192 slots for at
  // most 4096 codes keeps probes short.
  constexpr uint32_t kSlots = 8192;
  std::vector<uint32_t> keys(kSlots), vals(kSlots);
  std::vector<uint8_t> used(kSlots);
  std::string out;
  out.reserve(n / 2 + 16);
  BitWriter bits(out);
  int width = minCodeSize + 1;
  uint32_t next = eoi + 1;
  auto reset = [&] {
    std::fill(used.begin(), used.end(), uint8_t(0));
    width = minCodeSize + 1;
    next = eoi + 1;
  };
  bits.put(clear, width);
  if (n == 0) {
    bits.put(eoi, width);
    bits.flush();
    return out;
  }
  uint32_t cur = idx[0];
  TRJ_ASSERT(cur < clear, "GIF index exceeds the palette");
  for (size_t i = 1; i < n; ++i) {
    uint32_t c = idx[i];
    TRJ_ASSERT(c < clear, "GIF index exceeds the palette");
    uint32_t key = (cur << 8) | c;
    uint32_t slot = (key * 2654435761u) >> 19;  // 13-bit hash
    bool found = false;
    while (used[slot]) {
      if (keys[slot] == key) {
        found = true;
        break;
      }
      slot = (slot + 1) & (kSlots - 1);
    }
    if (found) {
      cur = vals[slot];
      continue;
    }
    bits.put(cur, width);
    used[slot] = 1;
    keys[slot] = key;
    vals[slot] = next;
    // The decoder adds this entry one code later; both widen once the code just
    // assigned needs width + 1 bits.
    if (next >= (1u << width) && width < 12) ++width;
    ++next;
    if (next == 4096) {
      bits.put(clear, width);
      reset();
    }
    cur = c;
  }
  bits.put(cur, width);
  // Reading that last code, the decoder adds one more entry and may widen.
  if (next == (1u << width) && width < 12) ++width;
  bits.put(eoi, width);
  bits.flush();
  return out;
}

}  // namespace trj
