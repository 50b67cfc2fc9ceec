// Arrays and broken archives for tests of the .npz readers.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "support/errors.hpp"
#include "trj/io/npy.hpp"

namespace trj::test {

/// A float64 array of zeros with the given shape.
inline NpyArray zerosArray(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  return NpyArray::fromDoubles(std::vector<double>(size_t(n), 0.0), shape);
}

/// A reader of a known .npz layout (loadAmass, loadBodyModel), run for its errors.
using NpzLoad = std::function<void(const std::string& path)>;

/// The error `load` gives for `base` with entry `name` set to `value`, written to `path`.
inline std::string errorWithEntry(const NpzArchive& base, const std::string& path, const NpzLoad& load,
                                  const std::string& name, NpyArray value) {
  NpzArchive a = base;
  a[name] = std::move(value);
  writeNpz(path, a);
  return inputErrorOf([&] { load(path); });
}

/// An entry of a broken archive: `entry` replaced by `value`.
struct BadEntry {
  std::string entry;
  NpyArray value;
};

/// `load` on copies of the good archive `base` written to `path`, each with one of
/// `required` missing or one entry replaced as in `bad`: every error must name the
/// file (by the file name of `path`) and the entry.
inline void expectEntryErrors(const NpzArchive& base, const std::string& path, const NpzLoad& load,
                              const std::vector<std::string>& required, const std::vector<BadEntry>& bad) {
  const std::string file = path.substr(path.find_last_of('/') + 1);
  for (const std::string& name : required) {
    NpzArchive a = base;
    a.erase(name);
    writeNpz(path, a);
    std::string msg = inputErrorOf([&] { load(path); });
    EXPECT_NE(msg.find("'" + name + "'"), std::string::npos) << name << " missing: " << msg;
    EXPECT_NE(msg.find(file), std::string::npos) << msg;
  }
  for (const BadEntry& c : bad) {
    std::string msg = errorWithEntry(base, path, load, c.entry, c.value);
    EXPECT_NE(msg.find("entry '" + c.entry + "'"), std::string::npos) << c.entry << ": " << msg;
    EXPECT_NE(msg.find(file), std::string::npos) << msg;
  }
}

}  // namespace trj::test
