// Random numbers that are the same on every platform: std::mt19937_64 is specified
// exactly, the distributions of <random> are not, so the draws are made here.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

namespace trj {

class Rng {
 public:
  explicit Rng(uint64_t seed) : g_(seed) {}
  /// Uniform in [a, b), from the generator's top 53 bits.
  double uniform(double a = 0, double b = 1) { return a + (b - a) * double(g_() >> 11) * 0x1.0p-53; }
  /// Uniform integer in [0, n).
  int index(int n) { return std::min(n - 1, int(uniform(0, n))); }
  /// Standard normal (Box-Muller; each call draws two uniforms and uses one).
  double normal() {
    const double u1 = (double(g_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = double(g_() >> 11) * 0x1.0p-53;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::mt19937_64 g_;
};

}  // namespace trj
