// Helpers for the fixed `char[N]` string fields of generated messages (std::array<char, N>).
// Always NUL-terminated; longer input is truncated, never overflowing.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstring>
#include <string_view>

namespace tofpipe::msgs {

/// Writes `text` into `field`, truncated to N − 1 chars, NUL-padded. Returns false if truncated.
template <std::size_t N>
constexpr bool set_string(std::array<char, N>& field, std::string_view text) noexcept {
  static_assert(N >= 1, "a fixed string needs room for its NUL");
  const std::size_t length = std::min(text.size(), N - 1);
  std::fill(field.begin(), field.end(), '\0');
  std::copy_n(text.data(), length, field.begin());
  return length == text.size();
}

/// The string up to the first NUL (or all N chars if a writer forgot the NUL).
template <std::size_t N>
constexpr std::string_view get_string(const std::array<char, N>& field) noexcept {
  std::size_t length = 0;
  while (length < N && field[length] != '\0') ++length;
  return std::string_view{field.data(), length};
}

}  // namespace tofpipe::msgs
