#include "rng.hpp"

#include <bit>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "error.hpp"

namespace compctl {
namespace {

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A different constant per coordinate keeps stream(s, g, i) apart from stream(s, i, g) and from Rng(s).
std::uint64_t mix(std::uint64_t seed, std::uint64_t generation, std::uint64_t index) {
  std::uint64_t x = seed ^ 0x5851f42d4c957f2dULL;
  std::uint64_t h = splitmix64(x);
  x = h ^ (generation * 0xd1342543de82ef95ULL + 0x2545f4914f6cdd1dULL);
  h = splitmix64(x);
  x = h ^ (index * 0xaf251af3b0f025b5ULL + 0x14057b7ef767814fULL);
  return splitmix64(x);
}

}  // namespace

Rng::Rng(std::uint64_t seed) {
  std::uint64_t x = seed;
  for (auto& word : s_) word = splitmix64(x);
}

Rng Rng::stream(std::uint64_t seed, std::uint64_t generation, std::uint64_t index) {
  return Rng(mix(seed, generation, index));
}

Rng Rng::split(std::uint64_t purpose) { return Rng(mix(next(), purpose, 0x6a09e667f3bcc909ULL)); }

std::uint64_t Rng::next() {
  const std::uint64_t result = std::rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = std::rotl(s_[3], 45);
  return result;
}

void Rng::fill(std::uint64_t* out, std::size_t n) {
  // The state in locals so that it stays in registers across the loop.
  std::uint64_t s0 = s_[0], s1 = s_[1], s2 = s_[2], s3 = s_[3];
  for (std::size_t k = 0; k < n; ++k) {
    out[k] = std::rotl(s1 * 5, 7) * 9;
    const std::uint64_t t = s1 << 17;
    s2 ^= s0;
    s3 ^= s1;
    s1 ^= s2;
    s0 ^= s3;
    s2 ^= t;
    s3 = std::rotl(s3, 45);
  }
  s_ = {s0, s1, s2, s3};
}

double Rng::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

double Rng::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * factor;
  has_spare_ = true;
  return u * factor;
}

std::uint64_t Rng::below(std::uint64_t n) {
  // Rejection from the largest multiple of n below 2^64: unbiased, and rarely loops.
  const std::uint64_t max = ~std::uint64_t{0};
  const std::uint64_t limit = max - max % n;
  std::uint64_t x;
  do x = next();
  while (x >= limit);
  return x % n;
}

nlohmann::json Rng::to_json() const {
  nlohmann::json words = nlohmann::json::array();
  for (auto w : s_) words.push_back(std::to_string(w));
  return {{"xoshiro256ss", words},
          {"has_spare", has_spare_},
          {"spare_bits", std::to_string(std::bit_cast<std::uint64_t>(spare_))}};
}

Rng Rng::from_json(const nlohmann::json& state) {
  try {
    Rng rng;
    const auto& words = state.at("xoshiro256ss");
    if (!words.is_array() || words.size() != 4) throw StateError("rng: 'xoshiro256ss' must hold 4 words");
    for (std::size_t i = 0; i < 4; ++i) rng.s_[i] = std::stoull(words[i].get<std::string>());
    rng.has_spare_ = state.at("has_spare").get<bool>();
    rng.spare_ = std::bit_cast<double>(static_cast<std::uint64_t>(std::stoull(state.at("spare_bits").get<std::string>())));
    return rng;
  } catch (const StateError&) {
    throw;
  } catch (const std::exception& e) {
    throw StateError(std::string("rng state is malformed: ") + e.what());
  }
}

}  // namespace compctl
