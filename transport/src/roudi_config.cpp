// A reader for the subset of TOML an iceoryx 2.0 RouDi config uses:
//   [general] version = 1      [[segment]]      [[segment.mempool]] size = N  count = N
// Written by hand (no TOML library in Debian 12's C++ set we use); anything else is an error
// naming the file and line, so a config RouDi would read differently is never silently accepted.
#include "tofpipe/transport/roudi_config.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <string_view>

#include "iceoryx_posh/mepoo/chunk_settings.hpp"
#include "tofpipe/transport/chunk_info.hpp"

namespace tofpipe::transport {
namespace {

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

bool parse_unsigned(std::string_view text, std::uint64_t& value) {
  std::string digits;
  for (char c : text) {
    if (c != '_') digits.push_back(c);  // TOML allows 1_000_000
  }
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  return ec == std::errc{} && end == digits.data() + digits.size() && !digits.empty();
}

}  // namespace

std::uint64_t RoudiConfig::largest_chunk_size() const noexcept {
  std::uint64_t largest = 0;
  for (const auto& pool : mempools) largest = std::max(largest, pool.size);
  return largest;
}

std::uint64_t RoudiConfig::total_bytes() const noexcept {
  std::uint64_t total = 0;
  for (const auto& pool : mempools) total += pool.size * pool.count;
  return total;
}

bool RoudiConfig::payload_fits(std::uint64_t payload_size,
                               std::uint64_t payload_alignment) const noexcept {
  if (payload_size > UINT32_MAX || payload_alignment > UINT32_MAX) return false;
  auto settings = iox::mepoo::ChunkSettings::create(static_cast<std::uint32_t>(payload_size),
                                                    static_cast<std::uint32_t>(payload_alignment),
                                                    sizeof(ChunkInfo), alignof(ChunkInfo));
  if (settings.has_error()) return false;
  // Conservative: the whole chunk (iceoryx ChunkHeader + our ChunkInfo + padding + payload) must
  // fit a pool's configured `size`, whether or not iceoryx adds header room on top of it.
  return settings.value().requiredChunkSize() <= largest_chunk_size();
}

Result<RoudiConfig> load_roudi_config(const std::string& path) {
  std::ifstream file(path);
  if (!file) {
    return Error{TransportError::config_error, "cannot open RouDi config '" + path +
                                                   "' (set TOFPIPE_ROUDI_CONFIG or pass the path)"};
  }
  RoudiConfig config;
  config.path = path;
  enum class Table { none, general, segment, mempool } table = Table::none;
  bool have_segment = false;
  std::string raw;
  int line_number = 0;
  auto fail = [&](const std::string& what) {
    return Error{TransportError::config_error,
                 path + ":" + std::to_string(line_number) + ": " + what};
  };
  while (std::getline(file, raw)) {
    ++line_number;
    std::string_view line = raw;
    if (const auto hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);
    line = trim(line);
    if (line.empty()) continue;
    if (line == "[general]") {
      table = Table::general;
    } else if (line == "[[segment]]") {
      table = Table::segment;
      have_segment = true;
    } else if (line == "[[segment.mempool]]") {
      if (!have_segment) return fail("[[segment.mempool]] before any [[segment]]");
      table = Table::mempool;
      config.mempools.push_back({});
    } else if (line.front() == '[') {
      return fail("unknown table " + std::string{line});
    } else {
      const auto equals = line.find('=');
      if (equals == std::string_view::npos)
        return fail("expected 'key = value', got '" + std::string{line} + "'");
      const std::string_view key = trim(line.substr(0, equals));
      const std::string_view value = trim(line.substr(equals + 1));
      std::uint64_t number = 0;
      if (table == Table::general && key == "version") {
        if (!parse_unsigned(value, number) || number != 1) return fail("general.version must be 1");
      } else if (table == Table::segment && (key == "reader" || key == "writer")) {
        // access groups: strings, not needed for sizing
      } else if (table == Table::mempool && (key == "size" || key == "count")) {
        if (!parse_unsigned(value, number) || number == 0) {
          return fail("mempool " + std::string{key} + " must be a positive integer, got '" +
                      std::string{value} + "'");
        }
        if (key == "size" && number % 8 != 0) return fail("mempool size must be a multiple of 8");
        (key == "size" ? config.mempools.back().size : config.mempools.back().count) = number;
      } else {
        return fail("unexpected key '" + std::string{key} + "'");
      }
    }
  }
  for (std::size_t i = 0; i < config.mempools.size(); ++i) {
    if (config.mempools[i].size == 0 || config.mempools[i].count == 0) {
      return Error{TransportError::config_error,
                   path + ": mempool " + std::to_string(i + 1) + " needs both size and count"};
    }
  }
  if (config.mempools.empty()) {
    return Error{TransportError::config_error, path + ": no [[segment.mempool]] defined"};
  }
  return config;
}

}  // namespace tofpipe::transport
