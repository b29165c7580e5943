// What the transport needs from a message type: the generated POD types of tofpipe::msgs
// (static constexpr kName, kVersion, kLayoutHash; standard-layout and trivially copyable, so the
// bytes mean the same thing in every process that maps the chunk).
#pragma once

#include <concepts>
#include <cstdint>
#include <string_view>
#include <type_traits>

namespace tofpipe::transport {

template <class M>
concept Message = std::is_trivially_copyable_v<M> && std::is_standard_layout_v<M> && requires {
  { M::kName } -> std::convertible_to<std::string_view>;
  { M::kVersion } -> std::convertible_to<std::uint32_t>;
  { M::kLayoutHash } -> std::convertible_to<std::uint64_t>;
};

/// Identity of a message type as carried in every chunk's user header.
struct TypeIdentity {
  std::string_view name;          ///< e.g. "MomentFrame"
  std::uint32_t version = 0;      ///< the .msg file's `version`
  std::uint64_t layout_hash = 0;  ///< FNV-1a over the canonical field list (see docs/transport.md)
  std::uint64_t size = 0;         ///< sizeof the C++ type [bytes]
  std::uint64_t alignment = 0;    ///< alignof the C++ type [bytes]
};

template <Message M>
constexpr TypeIdentity type_identity_of() noexcept {
  return TypeIdentity{M::kName, M::kVersion, M::kLayoutHash, sizeof(M), alignof(M)};
}

}  // namespace tofpipe::transport
