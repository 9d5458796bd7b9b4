#pragma once
/// FNV-1a, 64 bits: the one non-cryptographic hash for checksums and replay checks. A change of any one byte
/// always changes it (each step is a bijection of the running value).
#include <cstdint>
#include <optional>
#include <string>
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

/// h as 16 lower-case hex digits, the way hashes are written to files.
inline std::string hash_text(std::uint64_t h) {
  std::string text(16, '0');
  for (int i = 15; i >= 0; --i, h >>= 4) text[static_cast<std::size_t>(i)] = "0123456789abcdef"[h & 0xfU];
  return text;
}

/// The inverse of hash_text: nothing unless text is exactly 16 lower-case hex digits.
inline std::optional<std::uint64_t> hash_from_text(std::string_view text) {
  if (text.size() != 16) return std::nullopt;
  std::uint64_t h = 0;
  for (const char c : text) {
    const bool digit = c >= '0' && c <= '9', letter = c >= 'a' && c <= 'f';
    if (!digit && !letter) return std::nullopt;
    h = (h << 4) | static_cast<std::uint64_t>(digit ? c - '0' : c - 'a' + 10);
  }
  return h;
}

}  // namespace compctl
