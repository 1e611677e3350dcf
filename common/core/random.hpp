#pragma once
// Seeded randomness that replays bit for bit on any machine: std::mt19937_64's output is fixed by the
// standard, but std::uniform_real_distribution and friends are not, so the draws are done here.

#include <cmath>
#include <cstdint>
#include <random>

namespace swarm {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  // The seed of an independent stream `stream` (e.g. an agent id) derived from the scenario seed.
  static std::uint64_t seedOf(std::uint64_t seed, std::uint64_t stream) { return mix(seed ^ mix(stream + 1)); }
  static Rng forStream(std::uint64_t seed, std::uint64_t stream) { return Rng(seedOf(seed, stream)); }
  // Sub-stream `index` of a stream (e.g. one per control tick): its draws do not depend on how many draws
  // were taken before, so a tick that is processed twice, or not at all, changes nothing else.
  static Rng forStream(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
    return Rng(mix(seedOf(seed, stream) ^ mix(index + 1)));
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  // Uniform integer in [0, n), n > 0.
  std::uint64_t below(std::uint64_t n) { return static_cast<std::uint64_t>(uniform01() * static_cast<double>(n)); }
  // Standard normal (Box-Muller).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform01();
    while (u1 <= 0.0) u1 = uniform01();
    const double u2 = uniform01();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }

 private:
  // SplitMix64 finaliser: spreads nearby seeds apart.
  static std::uint64_t mix(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }

  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace swarm
