#pragma once
/// The one random number generator of compctl: xoshiro256** with our own uniform and normal samplers, so
/// that a seed gives the same numbers with every standard library, thread count and process count.
#include <array>
#include <cstddef>
#include <cstdint>

#include <nlohmann/json_fwd.hpp>

namespace compctl {

class Rng {
 public:
  /// A generator whose state is expanded from seed by splitmix64.
  explicit Rng(std::uint64_t seed = 0);

  /// An independent stream for (seed, generation, index): what a task uses to draw noise for one
  /// candidate, so the draw does not depend on which thread or process evaluates it.
  static Rng stream(std::uint64_t seed, std::uint64_t generation, std::uint64_t index);

  /// A child generator for a named purpose (purpose is any constant the caller picks); this generator
  /// advances by one draw.
  Rng split(std::uint64_t purpose);

  std::uint64_t next();
  /// The next n words into out: the same words as n calls of next(), without a call per word (the bulk
  /// path of samplers that draw millions of numbers, such as the RBM's).
  void fill(std::uint64_t* out, std::size_t n);
  /// Uniform in [0, 1), 53 random bits.
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi);
  /// Standard normal, Marsaglia's polar method (no library distribution involved).
  double normal();
  /// Uniform integer in [0, n); n must be > 0. Unbiased (rejection sampling).
  std::uint64_t below(std::uint64_t n);

  friend bool operator==(const Rng&, const Rng&) = default;

  /// The whole state, as JSON (numbers as decimal strings: JSON readers may round 64-bit integers).
  nlohmann::json to_json() const;
  /// Throws StateError on a malformed state.
  static Rng from_json(const nlohmann::json& state);

 private:
  std::array<std::uint64_t, 4> s_{};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace compctl
