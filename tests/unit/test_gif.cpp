// GIF files and their LZW compression, decoded back by an LZW decoder and a GIF
// reader written here from the GIF89a specification, and by stb_image.
#include <gtest/gtest.h>
#include <stb/stb_image.h>

#include <cstdlib>
#include <cstring>
#include <random>

#include "support/images.hpp"
#include "trj/core/error.hpp"
#include "trj/io/gif.hpp"
#include "trj/io/lzw.hpp"

using namespace trj;
using namespace trj::test;

namespace {

// ---- an independent GIF reader, written from the GIF89a specification ----------

std::vector<uint8_t> lzwDecode(const std::string& data, int minCodeSize) {
  const int clear = 1 << minCodeSize, eoi = clear + 1;
  std::vector<std::vector<uint8_t>> dict;
  auto resetDict = [&] {
    dict.clear();
    for (int i = 0; i < clear; ++i) dict.push_back({uint8_t(i)});
    dict.push_back({});
    dict.push_back({});
  };
  resetDict();
  int width = minCodeSize + 1;
  size_t bitPos = 0;
  auto read = [&](int w) -> int {
    int v = 0;
    for (int i = 0; i < w; ++i, ++bitPos) {
      if (bitPos / 8 >= data.size()) return -1;
      v |= ((uint8_t(data[bitPos / 8]) >> (bitPos % 8)) & 1) << i;
    }
    return v;
  };
  std::vector<uint8_t> out;
  int prev = -1;
  for (;;) {
    int code = read(width);
    if (code < 0) ADD_FAILURE() << "LZW data ended without an end code";
    if (code < 0 || code == eoi) break;
    if (code == clear) {
      resetDict();
      width = minCodeSize + 1;
      prev = -1;
      continue;
    }
    std::vector<uint8_t> entry;
    if (code < int(dict.size())) {
      entry = dict[size_t(code)];
    } else if (code == int(dict.size()) && prev >= 0) {
      entry = dict[size_t(prev)];
      entry.push_back(dict[size_t(prev)][0]);
    } else {
      ADD_FAILURE() << "invalid LZW code " << code;
      break;
    }
    out.insert(out.end(), entry.begin(), entry.end());
    if (prev >= 0 && dict.size() < 4096) {
      auto e = dict[size_t(prev)];
      e.push_back(entry[0]);
      dict.push_back(e);
      if (int(dict.size()) == (1 << width) && width < 12) ++width;
    }
    prev = code;
  }
  return out;
}

struct GifFile {
  int width = 0, height = 0, tableSize = 0;
  std::vector<Rgb> table;
  bool loops = false;
  std::vector<int> delays;
  std::vector<std::vector<uint8_t>> frames;  // decoded indices
  bool trailer = false;
};

int le16(const std::string& s, size_t at) { return uint8_t(s[at]) | (uint8_t(s[at + 1]) << 8); }

GifFile parseGif(const std::string& s) {
  GifFile g;
  EXPECT_EQ(s.substr(0, 6), "GIF89a");
  g.width = le16(s, 6);
  g.height = le16(s, 8);
  uint8_t flags = uint8_t(s[10]);
  EXPECT_TRUE(flags & 0x80) << "global colour table expected";
  g.tableSize = 1 << ((flags & 7) + 1);
  size_t p = 13;
  for (int i = 0; i < g.tableSize; ++i, p += 3) g.table.push_back({uint8_t(s[p]), uint8_t(s[p + 1]), uint8_t(s[p + 2])});
  auto subBlocks = [&](size_t& at) {
    std::string data;
    while (at < s.size()) {
      size_t len = uint8_t(s[at++]);
      if (len == 0) break;
      data += s.substr(at, len);
      at += len;
    }
    return data;
  };
  while (p < s.size()) {
    uint8_t b = uint8_t(s[p++]);
    if (b == 0x3B) {
      g.trailer = (p == s.size());
      break;
    }
    if (b == 0x21) {
      uint8_t label = uint8_t(s[p++]);
      size_t at = p;
      std::string data = subBlocks(at);
      if (label == 0xFF && data.substr(0, 11) == "NETSCAPE2.0") g.loops = true;
      if (label == 0xF9) g.delays.push_back(uint8_t(data[1]) | (uint8_t(data[2]) << 8));
      p = at;
    } else if (b == 0x2C) {
      EXPECT_EQ(le16(s, p), 0);
      EXPECT_EQ(le16(s, p + 2), 0);
      EXPECT_EQ(le16(s, p + 4), g.width);
      EXPECT_EQ(le16(s, p + 6), g.height);
      EXPECT_EQ(uint8_t(s[p + 8]) & 0x80, 0) << "no local colour table expected";
      p += 9;
      int minCode = uint8_t(s[p++]);
      size_t at = p;
      g.frames.push_back(lzwDecode(subBlocks(at), minCode));
      p = at;
    } else {
      ADD_FAILURE() << "unexpected GIF block 0x" << std::hex << int(b);
      break;
    }
  }
  return g;
}

}  // namespace

TEST(Gif, LzwRoundTripsThroughAnIndependentDecoder) {
  std::mt19937 rng(3);
  for (int minCode = 2; minCode <= 8; ++minCode) {
    for (size_t n : {size_t(0), size_t(1), size_t(2), size_t(5000), size_t(120000)}) {
      std::vector<uint8_t> idx(n);
      // Runs and noise: exercises long dictionary strings and table resets at 4096.
      for (size_t i = 0; i < n; ++i)
        idx[i] = uint8_t((i / 37) % 3 == 0 ? (i / 500) % (1u << minCode) : rng() % (1u << minCode));
      std::string enc = lzwEncode(idx.data(), n, minCode);
      EXPECT_EQ(lzwDecode(enc, minCode), idx) << "minCode " << minCode << " n " << n;
    }
  }
  std::vector<uint8_t> flat(300000, 1);  // one long run: few, long codes
  EXPECT_EQ(lzwDecode(lzwEncode(flat.data(), flat.size(), 2), 2), flat);
}

TEST(Gif, StructureFramesAndPixels) {
  std::vector<Rgb> colours = {{250, 250, 250}, {20, 20, 20}, {230, 120, 60}, {70, 130, 200}, {90, 170, 90}};
  std::vector<Image> frames;
  for (int k = 0; k < 5; ++k) frames.push_back(stripes(61, 33, 3 * k, colours));
  std::vector<const Image*> samples;
  for (auto& f : frames) samples.push_back(&f);
  GifWriter gif(61, 33, Palette::medianCut(samples), 25.0);
  for (auto& f : frames) gif.addFrame(f);
  EXPECT_EQ(gif.delayCentiseconds(), 4);
  const std::string bytes = gif.bytes();

  GifFile g = parseGif(bytes);
  EXPECT_EQ(g.width, 61);
  EXPECT_EQ(g.height, 33);
  EXPECT_EQ(g.tableSize, 8);  // 5 colours round up to 2^3
  EXPECT_TRUE(g.loops);
  EXPECT_TRUE(g.trailer);
  ASSERT_EQ(g.frames.size(), 5u);
  ASSERT_EQ(g.delays.size(), 5u);
  for (size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(g.delays[k], 4);
    ASSERT_EQ(g.frames[k].size(), size_t(61 * 33));
    for (int i = 0; i < 61 * 33; ++i) {
      Rgb want{frames[k].rgb[size_t(3 * i)], frames[k].rgb[size_t(3 * i + 1)], frames[k].rgb[size_t(3 * i + 2)]};
      ASSERT_EQ(g.table[g.frames[k][size_t(i)]], want) << "frame " << k << " pixel " << i;
    }
  }

  // stb_image, a third-party decoder, reads the same frames and pixels.
  int *delays = nullptr, w = 0, h = 0, z = 0, comp = 0;
  stbi_uc* data = stbi_load_gif_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()),
                                            int(bytes.size()), &delays, &w, &h, &z, &comp, 3);
  ASSERT_NE(data, nullptr) << stbi_failure_reason();
  EXPECT_EQ(w, 61);
  EXPECT_EQ(h, 33);
  EXPECT_EQ(z, 5);
  for (int k = 0; k < z; ++k)
    EXPECT_EQ(0, std::memcmp(data + size_t(k) * 61 * 33 * 3, frames[size_t(k)].rgb.data(), 61 * 33 * 3));
  stbi_image_free(data);
  std::free(delays);

  EXPECT_THROW(gif.encodeFrame(Image(10, 10)), InputError);
  EXPECT_THROW(GifWriter(0, 10, Palette::fixedCube(), 10), InputError);
  EXPECT_THROW(GifWriter(10, 10, Palette::fixedCube(), 0), InputError);
}

TEST(Gif, LargeNoisyFrameUsesTableResets) {
  Image img = noiseImage(300, 200, 11);
  GifWriter gif(300, 200, Palette::fixedCube(), 10);
  gif.addFrame(img);
  GifFile g = parseGif(gif.bytes());
  ASSERT_EQ(g.frames.size(), 1u);
  std::vector<uint8_t> want;
  Palette::fixedCube().quantize(img, want);
  EXPECT_EQ(g.frames[0], want);
  EXPECT_EQ(g.delays[0], 10);
}
