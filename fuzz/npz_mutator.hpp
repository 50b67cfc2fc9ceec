// A structure-aware libFuzzer mutator for .npz inputs (the npz, body_model, dmpl and
// amass harnesses; the checkpoint harness's LibTorch archives are zips too). Byte mutations of a zip archive almost always break a CRC-32 or a
// deflate stream, so the readers behind the zip layer would see nothing but
// "corrupt archive". This mutator opens the archive, changes one entry as a whole
// (its header or data bytes, its shape, its dtype, one element, or drops, copies or
// renames it) and writes a fresh archive (stored, sometimes deflated or ZIP64) with
// trj's own writeZip. One input in eight, and every input that is not a readable
// archive, gets libFuzzer's byte mutations instead, so the zip layer keeps its share
// (except a LibTorch archive's: see mutateNpz).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "trj/core/error.hpp"
#include "trj/io/npy.hpp"
#include "trj/io/zip_archive.hpp"

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t maxSize);

namespace trj::fuzz {

/// Values that probe a reader's checks: zero, negatives, a root parent, the edges of
/// int32/uint32/float, NaN and infinities.
inline double specialValue(std::mt19937& rng) {
  static const double v[] = {0,    1,     -1,     2,     3,    4294967295.0, 2147483648.0, -2147483649.0, 1e300,
                             -1e300, 1e-300, 3.5e38, 1e20, std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                             0.5, 52, 156, 165, 1e9};
  return v[rng() % (sizeof v / sizeof v[0])];
}

/// One structural change of the .npy blob `bytes` (left as it is when the change does
/// not apply); a member that is not a .npy gets byte mutations.
inline void mutateNpyEntry(std::string& bytes, std::mt19937& rng) {
  const auto raw = [&] {  // the bytes of the blob, header included (or of a member that is no .npy)
    const size_t size = bytes.size(), room = size + 64;
    bytes.resize(room);
    bytes.resize(LLVMFuzzerMutate(reinterpret_cast<uint8_t*>(&bytes[0]), size, room));
  };
  const unsigned op = rng() % 5;
  if (op == 0) return raw();
  NpyArray a;
  try {
    a = parseNpy(bytes, "mutator");
  } catch (const Error&) {
    return raw();
  }
  const auto numel = [](const std::vector<int64_t>& shape) {
    int64_t n = 1;
    for (int64_t s : shape) n *= s;
    return n;
  };
  if (op == 1) {  // a new shape: one dimension resized, added or dropped; data repeated or cut
    std::vector<int64_t> shape = a.shape;
    const unsigned how = rng() % 4;
    if (how == 0 || shape.empty()) shape.push_back(int64_t(1 + rng() % 3));
    else if (how == 1) shape.pop_back();
    else {
      int64_t& d = shape[rng() % shape.size()];
      const int64_t options[] = {0, 1, d - 1, d + 1, 2 * d, 3};
      d = std::max<int64_t>(0, options[rng() % 6]);
    }
    const int64_t n = numel(shape);
    if (n > 4096) return;
    std::vector<uint8_t> data(size_t(n * a.itemsize));
    for (size_t i = 0; i < data.size(); ++i) data[i] = a.data.empty() ? 0 : a.data[i % a.data.size()];
    a.shape = shape;
    a.data = std::move(data);
  } else if (op == 2) {  // another dtype, same values where it can hold them
    static const DType kinds[] = {DType::f4, DType::f8, DType::i1, DType::i4, DType::i8,
                                  DType::u1, DType::u4, DType::u8, DType::b1};
    try {
      std::vector<double> v = a.toDoubles("mutator");
      const DType t = kinds[rng() % 9];
      for (double& x : v)
        if (t != DType::f4 && t != DType::f8) x = std::round(x);
      a = NpyArray::fromDoubles(v, a.shape, t);
    } catch (const Error&) {
      a = NpyArray::fromString(rng() % 2 ? "male" : "b'female'", rng() % 2);
    }
  } else if (op == 3) {  // one element set to a special value
    if (a.numel() == 0 || a.dtype == DType::unicode || a.dtype == DType::bytes) return;
    std::vector<double> v = a.toDoubles("mutator");
    v[rng() % v.size()] = specialValue(rng);
    try {
      a = NpyArray::fromDoubles(v, a.shape, a.dtype);
    } catch (const Error&) {  // the dtype cannot hold it: write it as f8
      a = NpyArray::fromDoubles(v, a.shape, DType::f8);
    }
  } else {  // a 0-d array (a scalar, as mocap_framerate is)
    const double x = specialValue(rng);
    const bool whole = std::isfinite(x) && x == std::round(x) && std::fabs(x) < 9e18;
    a = NpyArray::fromDoubles({x}, {}, whole && rng() % 2 ? DType::i8 : DType::f8);
  }
  bytes = serializeNpy(a);
}

/// The custom mutator: see the file comment. Returns the new size (at most maxSize).
inline size_t mutateNpz(uint8_t* data, size_t size, size_t maxSize, unsigned seed) {
  std::mt19937 rng(seed);
  const bool bytes8 = rng() % 8 == 0;
  std::vector<std::pair<std::string, std::string>> members;  // name, bytes
  try {
    const std::string zip(reinterpret_cast<const char*>(data), size);
    const ZipReader reader(zip, "mutator");
    reader.checkConsistent();
    for (const ZipMember& m : reader.members()) {
      reader.checkMember(m, "mutator");
      members.emplace_back(m.name, reader.read(m, "mutator"));
    }
  } catch (const Error&) {
    return LLVMFuzzerMutate(data, size, maxSize);
  }
  // A LibTorch archive's TorchScript sources (archive/code/...) are left alone: torch
  // compiles them on load, and its parser crashes on malformed code (docs/fuzzing.md).
  std::vector<size_t> open;
  for (size_t i = 0; i < members.size(); ++i)
    if (members[i].first.find("/code/") == std::string::npos) open.push_back(i);
  if (open.empty() || (bytes8 && open.size() == members.size())) return LLVMFuzzerMutate(data, size, maxSize);
  const size_t k = open[rng() % open.size()];
  switch (rng() % 8) {
    case 0:
      if (members.size() > 1) members.erase(members.begin() + std::ptrdiff_t(k));
      break;
    case 1:  // the content of another entry
      members[k].second = members[open[rng() % open.size()]].second;
      break;
    case 2: {  // renamed: a name of the layout, dropped or doubled
      static const char* names[] = {"poses.npy", "trans.npy", "betas.npy", "dmpls.npy", "mocap_framerate.npy",
                                    "mocap_frame_rate.npy", "gender.npy", "v_template.npy", "f.npy",
                                    "shapedirs.npy", "posedirs.npy", "J_regressor.npy", "weights.npy",
                                    "kintree_table.npy", "eigvec.npy", "x.txt", ".npy"};
      members[k].first = names[rng() % (sizeof names / sizeof names[0])];
      break;
    }
    default:
      mutateNpyEntry(members[k].second, rng);
  }
  std::vector<ZipWriteMember> out;
  for (const auto& [name, bytes] : members) out.push_back({name, {std::string_view(bytes)}});
  std::ostringstream zip;
  try {
    writeZip(zip, out, /*deflate=*/rng() % 8 == 0, /*forceZip64=*/rng() % 8 == 0, 0);
  } catch (const Error&) {
    return LLVMFuzzerMutate(data, size, maxSize);
  }
  const std::string bytes = zip.str();
  if (bytes.size() > maxSize) return LLVMFuzzerMutate(data, size, maxSize);
  std::memcpy(data, bytes.data(), bytes.size());
  return bytes.size();
}

}  // namespace trj::fuzz

/// Put in a harness's file: libFuzzer then mutates its inputs with mutateNpz.
#define TRJ_FUZZ_NPZ_MUTATOR                                                                    \
  extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t maxSize,          \
                                            unsigned int seed) {                                 \
    return trj::fuzz::mutateNpz(data, size, maxSize, seed);                                      \
  }
