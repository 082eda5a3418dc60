// Deterministic random numbers and lattice noise for the simulator.
//
// std:: distributions are implementation-defined, so the generator carries
// its own (SplitMix64 and closed-form transforms): a seed gives the same
// scene on every platform and library version.
#pragma once

#include <cmath>
#include <cstdint>

namespace edgecarve::sim {

inline std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline std::uint64_t HashCombine(std::uint64_t a, std::uint64_t b) { return Mix64(a ^ Mix64(b)); }

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(Mix64(seed)) {}

  std::uint64_t Next() {
    state_ += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // [0, 1)
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // [lo, hi], inclusive.
  int UniformInt(int lo, int hi) {
    return lo + static_cast<int>(Next() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal (Box-Muller).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::uint64_t state_;
};

// Hashed lattice value in [-1, 1]. One multiply-xorshift round: the noise
// only needs to look random, and it is evaluated millions of times a frame.
inline float LatticeValue(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
  std::uint64_t h = (static_cast<std::uint64_t>(ix) * 0x9E3779B97F4A7C15ull) ^
                    (static_cast<std::uint64_t>(iy) * 0xC2B2AE3D27D4EB4Full) ^ seed;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return static_cast<float>(h >> 40) * (2.0f / 16777216.0f) - 1.0f;
}

// Smooth value noise in [-1, 1] with unit lattice spacing.
inline float ValueNoise(double x, double y, std::uint64_t seed) {
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx);
  const auto iy = static_cast<std::int64_t>(fy);
  const auto tx = static_cast<float>(x - fx);
  const auto ty = static_cast<float>(y - fy);
  const float sx = tx * tx * (3.0f - 2.0f * tx);
  const float sy = ty * ty * (3.0f - 2.0f * ty);
  const float a = LatticeValue(ix, iy, seed);
  const float b = LatticeValue(ix + 1, iy, seed);
  const float c = LatticeValue(ix, iy + 1, seed);
  const float d = LatticeValue(ix + 1, iy + 1, seed);
  const float top = a + (b - a) * sx;
  const float bottom = c + (d - c) * sx;
  return top + (bottom - top) * sy;
}

}  // namespace edgecarve::sim
