// A small "{}"-placeholder formatter for error messages of tofpipe::sim. The library links no fmt
// (its public dependencies are core and msgs only), so messages are built with an ostringstream:
// each "{...}" takes the next argument; a ".N" inside the braces sets N significant digits.
#pragma once

#include <sstream>
#include <string>
#include <string_view>

namespace tofpipe::sim::detail {

inline void format_rest(std::ostringstream& out, std::string_view text) {
  out << text;
}

template <class First, class... Rest>
void format_rest(std::ostringstream& out, std::string_view text, const First& first,
                 const Rest&... rest) {
  const std::size_t open = text.find('{');
  const std::size_t close = open == std::string_view::npos ? open : text.find('}', open);
  if (close == std::string_view::npos) {
    out << text;  // more arguments than placeholders: the rest are dropped
    return;
  }
  out << text.substr(0, open);
  const std::string_view spec = text.substr(open + 1, close - open - 1);
  const std::size_t dot = spec.find('.');
  const auto old_precision = out.precision();
  if (dot != std::string_view::npos && dot + 1 < spec.size()) {
    int digits = 0;
    for (std::size_t i = dot + 1; i < spec.size() && spec[i] >= '0' && spec[i] <= '9'; ++i) {
      digits = digits * 10 + (spec[i] - '0');
    }
    if (digits > 0) out.precision(digits);
  }
  out << first;
  out.precision(old_precision);
  format_rest(out, text.substr(close + 1), rest...);
}

/// format_text("quad {} at {:.4g} Hz", 3, 2.3e7) == "quad 3 at 2.3e+07 Hz".
template <class... Args>
std::string format_text(std::string_view text, const Args&... args) {
  std::ostringstream out;
  format_rest(out, text, args...);
  return out.str();
}

}  // namespace tofpipe::sim::detail
