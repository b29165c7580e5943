// Minimal reader for /work/shared/vectors/moments.jsonl (test support, no JSON library): one JSON
// object per line whose values are numbers, booleans, strings and (nested) arrays of numbers.
// Fails loudly (gtest-independent: returns an error string naming line and column).
#pragma once

#include <cctype>
#include <complex>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace tofpipe::core::testing {

struct JsonValue {
  enum class Kind { null, boolean, number, string, array, object } kind = Kind::null;
  bool boolean = false;
  double number = 0;
  std::string string;
  std::vector<JsonValue> array;
  std::map<std::string, JsonValue> object;

  bool has(const std::string& key) const { return object.count(key) != 0; }
  const JsonValue& at(const std::string& key) const { return object.at(key); }
  std::vector<double> numbers() const {
    std::vector<double> v;
    for (const auto& x : array) v.push_back(x.number);
    return v;
  }
  /// [[re, im], ...] → complex moments.
  std::vector<std::complex<double>> complexes() const {
    std::vector<std::complex<double>> v;
    for (const auto& x : array) v.emplace_back(x.array.at(0).number, x.array.at(1).number);
    return v;
  }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : s_(text) {}
  bool parse(JsonValue& out, std::string& error) {
    if (!value(out)) {
      error = "JSON error at column " + std::to_string(pos_) + ": " + error_;
      return false;
    }
    skip();
    if (pos_ != s_.size()) {
      error = "trailing characters at column " + std::to_string(pos_);
      return false;
    }
    return true;
  }

 private:
  void skip() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  bool fail(const char* what) {
    error_ = what;
    return false;
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (s_.compare(pos_, w.size(), w) != 0) return false;
    pos_ += w.size();
    return true;
  }
  bool string(std::string& out) {
    if (s_[pos_] != '"') return fail("expected string");
    ++pos_;
    while (pos_ < s_.size() && s_[pos_] != '"') {
      if (s_[pos_] == '\\') {
        ++pos_;
        if (pos_ >= s_.size()) return fail("bad escape");
      }
      out += s_[pos_++];
    }
    if (pos_ >= s_.size()) return fail("unterminated string");
    ++pos_;
    return true;
  }
  bool value(JsonValue& v) {
    skip();
    if (pos_ >= s_.size()) return fail("unexpected end");
    const char c = s_[pos_];
    if (c == '{') {
      v.kind = JsonValue::Kind::object;
      ++pos_;
      skip();
      if (s_[pos_] == '}') return ++pos_, true;
      for (;;) {
        skip();
        std::string key;
        if (!string(key)) return false;
        skip();
        if (s_[pos_] != ':') return fail("expected ':'");
        ++pos_;
        if (!value(v.object[key])) return false;
        skip();
        if (s_[pos_] == ',') {
          ++pos_;
          continue;
        }
        if (s_[pos_] == '}') return ++pos_, true;
        return fail("expected ',' or '}'");
      }
    }
    if (c == '[') {
      v.kind = JsonValue::Kind::array;
      ++pos_;
      skip();
      if (s_[pos_] == ']') return ++pos_, true;
      for (;;) {
        v.array.emplace_back();
        if (!value(v.array.back())) return false;
        skip();
        if (s_[pos_] == ',') {
          ++pos_;
          continue;
        }
        if (s_[pos_] == ']') return ++pos_, true;
        return fail("expected ',' or ']'");
      }
    }
    if (c == '"') {
      v.kind = JsonValue::Kind::string;
      return string(v.string);
    }
    if (literal("true")) {
      v.kind = JsonValue::Kind::boolean;
      v.boolean = true;
      return true;
    }
    if (literal("false")) {
      v.kind = JsonValue::Kind::boolean;
      return true;
    }
    if (literal("null")) return true;
    std::size_t used = 0;
    try {
      v.number = std::stod(s_.substr(pos_, 40), &used);
    } catch (...) {
      return fail("expected a value");
    }
    v.kind = JsonValue::Kind::number;
    pos_ += used;
    return true;
  }

  const std::string& s_;
  std::size_t pos_ = 0;
  std::string error_;
};

/// All lines of a JSON-lines file; `error` names the file and line on failure.
inline std::vector<JsonValue> read_json_lines(const std::string& path, std::string& error) {
  std::vector<JsonValue> out;
  std::ifstream in(path);
  if (!in) {
    error = "cannot open " + path;
    return out;
  }
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    JsonValue v;
    std::string e;
    if (!JsonParser(line).parse(v, e)) {
      error = path + ":" + std::to_string(number) + ": " + e;
      return {};
    }
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace tofpipe::core::testing
