// Portable seeded draws (libstdc++'s distributions are not specified bit-for-bit across
// implementations; these are, given std::mt19937_64).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace uav_sim {

// SplitMix64 finaliser: decorrelates nearby seeds (layout ids, seed + i).
inline uint64_t mixSeed(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);  // [0, 1)
}

inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * uniform01(rng);
}

// Marsaglia's polar method (no trigonometry), both outputs used.
class GaussianSource {
 public:
  double next(std::mt19937_64& rng) {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform01(rng) - 1.0;
      v = 2.0 * uniform01(rng) - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    have_spare_ = true;
    return u * f;
  }

 private:
  double spare_ = 0.0;
  bool have_spare_ = false;
};

}  // namespace uav_sim
