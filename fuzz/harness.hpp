// The two libFuzzer callbacks of a harness around one entry point of
// entry_points.hpp: the input's bytes as a std::string, nothing kept between inputs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "entry_points.hpp"

#define TRJ_FUZZ_HARNESS(entry)                                                   \
  extern "C" int LLVMFuzzerInitialize(int*, char***) {                            \
    trj::fuzz::initialize();                                                      \
    return 0;                                                                     \
  }                                                                               \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {       \
    entry(std::string(reinterpret_cast<const char*>(data), size));                \
    return 0;                                                                     \
  }
