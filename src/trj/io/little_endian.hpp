// Little-endian fields of the binary formats trj reads and writes (PC2, glTF/GLB,
// zip): explicit byte order, so files do not depend on the host. `load*` read and
// `store*` write at a pointer; `append*` add to the end of a byte string.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>

namespace trj::little_endian {

static_assert(sizeof(float) == 4, "the formats store 32-bit floats");

inline uint16_t loadU16(const unsigned char* p) { return uint16_t(p[0] | (p[1] << 8)); }
inline uint32_t loadU32(const unsigned char* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
inline uint64_t loadU64(const unsigned char* p) { return uint64_t(loadU32(p)) | uint64_t(loadU32(p + 4)) << 32; }
inline int32_t loadI32(const unsigned char* p) {
  uint32_t u = loadU32(p);
  int32_t v;
  std::memcpy(&v, &u, 4);
  return v;
}
inline float loadF32(const unsigned char* p) {
  uint32_t u = loadU32(p);
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}

inline void storeU16(unsigned char* p, uint32_t u) {
  p[0] = static_cast<unsigned char>(u & 255);
  p[1] = static_cast<unsigned char>((u >> 8) & 255);
}
inline void storeU32(unsigned char* p, uint32_t u) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<unsigned char>((u >> (8 * i)) & 255);
}
inline void storeF32(unsigned char* p, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  storeU32(p, u);
}

/// The low 16, 32 or all 64 bits of `v`.
inline void appendU16(std::string& s, uint64_t v) {
  s.push_back(char(v & 0xFF));
  s.push_back(char((v >> 8) & 0xFF));
}
inline void appendU32(std::string& s, uint64_t v) {
  appendU16(s, v & 0xFFFF);
  appendU16(s, (v >> 16) & 0xFFFF);
}
inline void appendU64(std::string& s, uint64_t v) {
  appendU32(s, v & 0xFFFFFFFFu);
  appendU32(s, v >> 32);
}
inline void appendI32(std::string& s, int32_t v) {
  uint32_t u;
  std::memcpy(&u, &v, 4);
  appendU32(s, u);
}
inline void appendF32(std::string& s, float v) {
  uint32_t u;
  std::memcpy(&u, &v, 4);
  appendU32(s, u);
}

}  // namespace trj::little_endian
