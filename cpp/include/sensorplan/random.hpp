// The engine's random number generator (nsga2.hpp: all randomness comes from one seeded stream).
#pragma once

#include <array>
#include <cstdint>

namespace sensorplan {

// xoshiro256** (Blackman & Vigna 2018), seeded through splitmix64. Written out instead of <random>
// so the stream, the doubles drawn from it and the saved state are the same on every platform.
class Random {
 public:
  explicit Random(std::uint64_t seed = 1);
  std::uint64_t next();
  double uniform();                      // in [0, 1), 53 random bits
  std::uint64_t below(std::uint64_t n);  // uniform in [0, n), n > 0, without modulo bias
  bool coin() { return (next() >> 63) != 0; }
  const std::array<std::uint64_t, 4>& state() const { return s_; }
  void set_state(const std::array<std::uint64_t, 4>& s) { s_ = s; }

 private:
  std::array<std::uint64_t, 4> s_;
};

}  // namespace sensorplan
