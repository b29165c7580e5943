#include "tofpipe/outputs/output_formats.hpp"

#include <stdexcept>

namespace tofpipe::outputs {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::string OutputFormats::to_string() const {
  std::string out;
  auto add = [&](bool on, const char* name) {
    if (!on) return;
    if (!out.empty()) out += ',';
    out += name;
  };
  add(exr, "exr");
  add(png, "png");
  add(pcd, "pcd");
  add(ply, "ply");
  return out;
}

OutputFormats parse_output_formats(std::string_view list) {
  OutputFormats formats;
  std::string_view rest = list;
  while (true) {
    const std::size_t comma = rest.find(',');
    const std::string_view entry = trim(rest.substr(0, comma));
    if (entry == "exr") {
      formats.exr = true;
    } else if (entry == "png") {
      formats.png = true;
    } else if (entry == "pcd") {
      formats.pcd = true;
    } else if (entry == "ply") {
      formats.ply = true;
    } else if (!entry.empty() || comma != std::string_view::npos) {
      throw std::invalid_argument("formats '" + std::string(list) + "': unknown format '" +
                                  std::string(entry) + "' (choose from exr, png, pcd, ply)");
    }
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  if (!formats.any()) {
    throw std::invalid_argument("formats '" + std::string(list) +
                                "': no format given (choose from exr, png, pcd, ply)");
  }
  return formats;
}

}  // namespace tofpipe::outputs
