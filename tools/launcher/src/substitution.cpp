#include "tofpipe/launcher/substitution.hpp"

#include <cstdlib>
#include <vector>

#include <fmt/format.h>

namespace tofpipe::launcher {
namespace {

std::vector<std::string> split_words(std::string_view text) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < text.size() && text[i] != ' ' && text[i] != '\t') ++i;
    if (i > start) words.emplace_back(text.substr(start, i - start));
  }
  return words;
}

}  // namespace

std::string substitute(std::string_view text, const SubstitutionContext& context,
                       const runtime::Origin& origin) {
  std::string out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t open = text.find("$(", pos);
    if (open == std::string_view::npos) {
      out.append(text.substr(pos));
      break;
    }
    out.append(text.substr(pos, open - pos));
    const std::size_t close = text.find(')', open + 2);
    if (close == std::string_view::npos) {
      throw runtime::ConfigError(
          fmt::format("{}: unterminated substitution in '{}'", origin.to_string(), text));
    }
    const std::string_view inner = text.substr(open + 2, close - open - 2);
    const std::vector<std::string> words = split_words(inner);
    const std::string kind = words.empty() ? "" : words[0];
    if (kind == "arg" && words.size() == 2) {
      const auto it =
          context.args != nullptr ? context.args->find(words[1]) : decltype(context.args->end()){};
      if (context.args == nullptr || it == context.args->end()) {
        std::string declared;
        if (context.args != nullptr) {
          for (const auto& [name, value] : *context.args) {
            declared += declared.empty() ? name : ", " + name;
          }
        }
        throw runtime::ConfigError(
            fmt::format("{}: unknown launch argument '{}' in '$({})' (declared: {})",
                        origin.to_string(), words[1], inner, declared.empty() ? "none" : declared));
      }
      out.append(it->second);
    } else if (kind == "env" && (words.size() == 2 || words.size() == 3)) {
      const char* value = std::getenv(words[1].c_str());
      if (value != nullptr) {
        out.append(value);
      } else if (words.size() == 3) {
        out.append(words[2]);
      } else {
        throw runtime::ConfigError(fmt::format(
            "{}: environment variable '{}' is not set (use $(env {} <default>) for a default)",
            origin.to_string(), words[1], words[1]));
      }
    } else if (kind == "dirname" && words.size() == 1) {
      out.append(context.launch_file_dir);
    } else {
      throw runtime::ConfigError(fmt::format(
          "{}: unknown substitution '$({})' (known: $(arg name), $(env VAR), $(env VAR default), "
          "$(dirname))",
          origin.to_string(), inner));
    }
    pos = close + 1;
  }
  return out;
}

}  // namespace tofpipe::launcher
