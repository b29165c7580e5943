// Scene file and camera lookup shared by the front ends (scene_lookup.hpp).
#include "tofpipe/sim/scene_lookup.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <filesystem>

namespace tofpipe::sim {

namespace fs = std::filesystem;

std::string resolve_source_path(const std::string& path, const std::string& source_root) {
  if (fs::exists(path) || fs::path(path).is_absolute()) return path;
  const fs::path in_tree = fs::path(source_root) / path;
  return fs::exists(in_tree) ? in_tree.string() : path;
}

std::optional<std::uint32_t> find_camera(const Scene& scene,
                                         const std::string& name_or_index) noexcept {
  const bool numeric =
      !name_or_index.empty() && std::all_of(name_or_index.begin(), name_or_index.end(), [](char c) {
        return std::isdigit(static_cast<unsigned char>(c)) != 0;
      });
  if (numeric) {
    unsigned long long index = 0;
    const char* end = name_or_index.data() + name_or_index.size();
    const auto [ptr, ec] = std::from_chars(name_or_index.data(), end, index);
    if (ec == std::errc() && ptr == end && index < scene.cameras.size())
      return static_cast<std::uint32_t>(index);
  }
  for (std::size_t i = 0; i < scene.cameras.size(); ++i)
    if (scene.cameras[i].name == name_or_index) return static_cast<std::uint32_t>(i);
  return std::nullopt;
}

std::optional<std::uint32_t> find_camera_or_only(const Scene& scene,
                                                 const std::string& name_or_index) noexcept {
  if (const auto index = find_camera(scene, name_or_index)) return index;
  if (scene.cameras.size() == 1) return 0u;
  return std::nullopt;
}

std::string camera_list(const Scene& scene) {
  std::string names;
  for (std::size_t i = 0; i < scene.cameras.size(); ++i)
    names += (names.empty() ? "" : ", ") + std::to_string(i) + " = " + scene.cameras[i].name;
  return names;
}

}  // namespace tofpipe::sim
