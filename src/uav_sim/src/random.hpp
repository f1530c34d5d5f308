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

// Standard normal draws by Marsaglia & Tsang's ziggurat (128 layers): one 64-bit draw per
// sample in ~99 % of cases; the layer comes from the low bits, the value from the high 32 bits.
class Ziggurat {
 public:
  static const Ziggurat& instance() {
    static const Ziggurat z;
    return z;
  }

  double operator()(std::mt19937_64& rng) const {
    for (;;) {
      const uint64_t bits = rng();
      const int iz = static_cast<int>(bits & 127u);
      const int32_t hz = static_cast<int32_t>(static_cast<uint32_t>(bits >> 32));
      const double x = hz * wn_[iz];
      if (static_cast<uint32_t>(std::abs(static_cast<int64_t>(hz))) < kn_[iz]) return x;
      if (iz == 0) {  // the tail beyond r
        double tx, ty;
        do {
          tx = -std::log(1.0 - uniform01(rng)) / kR;
          ty = -std::log(1.0 - uniform01(rng));
        } while (ty + ty < tx * tx);
        return hz > 0 ? kR + tx : -kR - tx;
      }
      if (fn_[iz] + uniform01(rng) * (fn_[iz - 1] - fn_[iz]) < std::exp(-0.5 * x * x)) return x;
    }
  }

 private:
  static constexpr double kR = 3.442619855899;
  static constexpr double kV = 9.91256303526217e-3;

  Ziggurat() {
    const double m = 2147483648.0;  // 2^31
    double dn = kR, tn = kR;
    const double q = kV / std::exp(-0.5 * dn * dn);
    kn_[0] = static_cast<uint32_t>((dn / q) * m);
    kn_[1] = 0;
    wn_[0] = q / m;
    wn_[127] = dn / m;
    fn_[0] = 1.0;
    fn_[127] = std::exp(-0.5 * dn * dn);
    for (int i = 126; i >= 1; --i) {
      dn = std::sqrt(-2.0 * std::log(kV / dn + std::exp(-0.5 * dn * dn)));
      kn_[i + 1] = static_cast<uint32_t>((dn / tn) * m);
      tn = dn;
      fn_[i] = std::exp(-0.5 * dn * dn);
      wn_[i] = dn / m;
    }
  }

  uint32_t kn_[128];
  double wn_[128];
  double fn_[128];
};

}  // namespace uav_sim
