#pragma once
/// FNV-1a, 64 bits: the one non-cryptographic hash for checksums and replay checks. A change of any one byte
/// always changes it (each step is a bijection of the running value).
#include <cstdint>
#include <string_view>

namespace compctl {

inline constexpr std::uint64_t kFnv1aStart = 14695981039346656037ULL;

/// The hash of bytes, continuing from h (kFnv1aStart for a fresh one).
inline std::uint64_t fnv1a(std::string_view bytes, std::uint64_t h = kFnv1aStart) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

/// The hash of the 8 bytes of value, least significant first, continuing from h.
inline std::uint64_t fnv1a(std::uint64_t value, std::uint64_t h) {
  for (int b = 0; b < 64; b += 8) {
    h ^= (value >> b) & 0xffU;
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace compctl
