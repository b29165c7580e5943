#include "tofpipe/launcher/node_lookup.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>

namespace tofpipe::launcher {
namespace fs = std::filesystem;

namespace {
constexpr std::string_view kPrefix = "tofpipe_node_";

bool is_executable_file(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec) && ::access(path.c_str(), X_OK) == 0;
}
}  // namespace

std::string self_directory() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path().string() : exe.parent_path().string();
}

std::vector<std::string> node_search_path() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("TOFPIPE_NODE_PATH"); env != nullptr) {
    std::string_view rest = env;
    while (!rest.empty()) {
      const auto colon = rest.find(':');
      const std::string_view dir = rest.substr(0, colon);
      if (!dir.empty()) dirs.emplace_back(dir);
      if (colon == std::string_view::npos) break;
      rest.remove_prefix(colon + 1);
    }
  }
  const std::string self = self_directory();
  dirs.push_back(self);
  dirs.push_back((fs::path(self) / ".." / "lib" / "tofpipe").lexically_normal().string());
  return dirs;
}

std::optional<std::string> find_node_executable(const std::string& type) {
  for (const auto& dir : node_search_path()) {
    const fs::path candidate = fs::path(dir) / (std::string(kPrefix) + type);
    if (is_executable_file(candidate)) return fs::absolute(candidate).lexically_normal().string();
  }
  return std::nullopt;
}

std::vector<std::string> available_node_types() {
  std::set<std::string> types;
  for (const auto& dir : node_search_path()) {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.rfind(kPrefix, 0) == 0 && is_executable_file(it->path())) {
        types.insert(name.substr(kPrefix.size()));
      }
    }
  }
  return {types.begin(), types.end()};
}

}  // namespace tofpipe::launcher
