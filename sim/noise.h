// Seeded noise for the simulator: independent streams derived from one
// scenario seed, uniform and standard-normal variates drawn from a
// std::mt19937_64. Written out here (not std::normal_distribution) so that a
// seed gives the same numbers with every standard library.
//
// Stream ids in use (DeriveSeed(seed, id)), so that the plant and the camera
// fed the same scenario seed do not share numbers:
//   1  KinematicPlant wheel slip
//   2  Camera pose noise
//   3  Camera frame drops
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace diffctl {

/// SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mix.
inline std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// The seed of stream `stream_id` of a run seeded with `seed`.
inline std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t stream_id) {
  return SplitMix64(SplitMix64(seed) ^ SplitMix64(stream_id + 0x5851F42D4C957F2Dull));
}

/// Uniform in [0, 1) with 53 random bits: (g() >> 11)·2⁻⁵³. One engine call.
inline double Uniform01(std::mt19937_64& g) {
  return static_cast<double>(g() >> 11) * (1.0 / 9007199254740992.0);
}

/// N(0, 1) by Marsaglia's polar method; keeps the second variate of each pair.
/// Never allocates.
class StandardNormal {
 public:
  double operator()(std::mt19937_64& g) {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0, v = 0.0, s = 0.0;
    do {
      u = 2.0 * Uniform01(g) - 1.0;
      v = 2.0 * Uniform01(g) - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    has_spare_ = true;
    return u * m;
  }

 private:
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace diffctl
