// `tofpipe moments` (format in moments_command.hpp).
#include "moments_command.hpp"

#include <CLI/CLI.hpp>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "tofpipe/core/conventions.hpp"
#include "tofpipe/core/mese.hpp"
#include "tofpipe/core/mese_range.hpp"
#include "tofpipe/core/pisarenko.hpp"
#include "tofpipe/core/pisarenko_range.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/core/toeplitz.hpp"

namespace tofpipe::cli {

namespace {

using core::Complex;
using core::PixelStatus;

// ---- one pixel ------------------------------------------------------------------------------

struct MomentRecord {
  int m = 0;
  double frequency_hz = 0;
  std::vector<Complex<double>> b;  // b[0..m]
  std::string id_json;             // the "id" value re-serialised, or empty
};

/// A bad field: what and where (the line is added by the caller).
struct FieldError {
  std::string field;
  std::string problem;
  std::string value;
};

// ---- a small JSON reader (objects, arrays, numbers, strings, true/false/null) ---------------

struct JsonValue;
using JsonArray = std::vector<JsonValue>;
using JsonObject = std::vector<std::pair<std::string, JsonValue>>;
struct JsonValue {
  std::variant<std::nullptr_t, bool, double, std::string, JsonArray, JsonObject> v;
  std::string text;  // the source text of a scalar (for messages)
};

class JsonParser {
 public:
  explicit JsonParser(std::string_view s) : s_(s) {}
  std::optional<JsonValue> parse(std::string& error) {
    auto v = value(0);
    skip_ws();
    if (v && pos_ != s_.size()) {
      error_ = "unexpected text after the JSON value at column " + std::to_string(pos_ + 1);
      v.reset();
    }
    if (!v) error = error_;
    return v;
  }

 private:
  static constexpr int kMaxDepth = 16;
  void skip_ws() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\r')) ++pos_;
  }
  std::optional<JsonValue> fail(const std::string& what) {
    if (error_.empty()) error_ = what + " at column " + std::to_string(pos_ + 1);
    return std::nullopt;
  }
  std::optional<JsonValue> value(int depth) {
    if (depth > kMaxDepth) return fail("nesting too deep");
    skip_ws();
    if (pos_ >= s_.size()) return fail("unexpected end of line");
    const char c = s_[pos_];
    if (c == '{') return object(depth);
    if (c == '[') return array(depth);
    if (c == '"') {
      auto str = string();
      if (!str) return std::nullopt;
      JsonValue v{*str, "\"" + *str + "\""};
      return v;
    }
    for (const auto& [word, val] :
         {std::pair<std::string_view, int>{"true", 1}, {"false", 0}, {"null", -1}}) {
      if (s_.substr(pos_, word.size()) == word) {
        pos_ += word.size();
        JsonValue v;
        if (val < 0)
          v.v = nullptr;
        else
          v.v = bool(val);
        v.text = std::string(word);
        return v;
      }
    }
    return number();
  }
  std::optional<std::string> string() {
    ++pos_;  // opening quote
    std::string out;
    while (pos_ < s_.size() && s_[pos_] != '"') {
      if (s_[pos_] == '\\' && pos_ + 1 < s_.size()) ++pos_;  // keep escaped char as is
      out.push_back(s_[pos_++]);
    }
    if (pos_ >= s_.size()) {
      fail("unterminated string");
      return std::nullopt;
    }
    ++pos_;
    return out;
  }
  std::optional<JsonValue> number() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() &&
           std::string_view("+-0123456789.eE").find(s_[pos_]) != std::string_view::npos)
      ++pos_;
    const std::string text(s_.substr(start, pos_ - start));
    if (text.empty()) {
      // Take the offending token for the message.
      std::size_t end = pos_;
      while (end < s_.size() && std::string_view(",]} ").find(s_[end]) == std::string_view::npos)
        ++end;
      // A bare word (e.g. abc): kept as a non-number; the field check reports it by name.
      JsonValue v;
      v.v = nullptr;
      v.text = std::string(s_.substr(pos_, end - pos_));
      pos_ = end;
      return v;
    }
    double value = 0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    JsonValue v;
    v.text = text;
    if (ec != std::errc() || ptr != text.data() + text.size()) {
      v.v = nullptr;  // not a number: the field check names it
    } else {
      v.v = value;
    }
    return v;
  }
  std::optional<JsonValue> array(int depth) {
    ++pos_;
    JsonArray items;
    skip_ws();
    if (pos_ < s_.size() && s_[pos_] == ']') {
      ++pos_;
      return JsonValue{std::move(items), "[]"};
    }
    while (true) {
      auto item = value(depth + 1);
      if (!item) return std::nullopt;
      items.push_back(std::move(*item));
      skip_ws();
      if (pos_ < s_.size() && s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < s_.size() && s_[pos_] == ']') {
        ++pos_;
        return JsonValue{std::move(items), "[...]"};
      }
      return fail("expected ',' or ']'");
    }
  }
  std::optional<JsonValue> object(int depth) {
    ++pos_;
    JsonObject members;
    skip_ws();
    if (pos_ < s_.size() && s_[pos_] == '}') {
      ++pos_;
      return JsonValue{std::move(members), "{}"};
    }
    while (true) {
      skip_ws();
      if (pos_ >= s_.size() || s_[pos_] != '"') return fail("expected a quoted key");
      auto key = string();
      if (!key) return std::nullopt;
      skip_ws();
      if (pos_ >= s_.size() || s_[pos_] != ':') return fail("expected ':' after key");
      ++pos_;
      auto member = value(depth + 1);
      if (!member) return std::nullopt;
      members.emplace_back(std::move(*key), std::move(*member));
      skip_ws();
      if (pos_ < s_.size() && s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < s_.size() && s_[pos_] == '}') {
        ++pos_;
        return JsonValue{std::move(members), "{...}"};
      }
      return fail("expected ',' or '}'");
    }
  }

  std::string_view s_;
  std::size_t pos_ = 0;
  std::string error_;
};

const JsonValue* member(const JsonObject& object, std::string_view key) {
  for (const auto& [k, v] : object)
    if (k == key) return &v;
  return nullptr;
}

std::string serialise_scalar(const JsonValue& v) {
  if (const auto* s = std::get_if<std::string>(&v.v)) return "\"" + *s + "\"";
  if (std::holds_alternative<double>(v.v) || std::holds_alternative<bool>(v.v)) return v.text;
  return "null";
}

// ---- field checks ---------------------------------------------------------------------------

std::optional<FieldError> check_m(double value, const std::string& text, int& m) {
  if (!std::isfinite(value) || value != std::floor(value) || value < 1 || value > core::kMaxOrder)
    return FieldError{"m", "must be an integer in 1.." + std::to_string(core::kMaxOrder), text};
  m = static_cast<int>(value);
  return std::nullopt;
}

std::optional<FieldError> check_frequency(double value, const std::string& text, double& f) {
  if (!std::isfinite(value) || !(value > 0))
    return FieldError{"f", "base frequency [Hz] must be a positive finite number", text};
  f = value;
  return std::nullopt;
}

std::optional<FieldError> check_b0_real(const MomentRecord& r, const std::string& field,
                                        const std::string& text) {
  if (std::fabs(r.b[0].imag()) > 1e-9 * std::max(1.0, std::fabs(r.b[0].real())))
    return FieldError{field, "b_0 must be real (imaginary part 0)", text};
  return std::nullopt;
}

std::optional<FieldError> parse_json_record(std::string_view line, MomentRecord& record) {
  std::string error;
  JsonParser parser(line);
  const auto root = parser.parse(error);
  if (!root) return FieldError{"(line)", "not valid JSON: " + error, std::string(line)};
  const auto* object = std::get_if<JsonObject>(&root->v);
  if (!object) return FieldError{"(line)", "expected a JSON object", std::string(line)};
  const auto number_of = [](const JsonValue* v) -> std::optional<double> {
    if (!v) return std::nullopt;
    if (const auto* d = std::get_if<double>(&v->v)) return *d;
    return std::nullopt;
  };
  const JsonValue* m_value = member(*object, "m");
  if (!m_value) return FieldError{"m", "missing", ""};
  const auto m = number_of(m_value);
  if (!m) return FieldError{"m", "not a number", m_value->text};
  if (auto e = check_m(*m, m_value->text, record.m)) return e;
  const JsonValue* f_value = member(*object, "f");
  if (!f_value) return FieldError{"f", "missing", ""};
  const auto f = number_of(f_value);
  if (!f) return FieldError{"f", "not a number", f_value->text};
  if (auto e = check_frequency(*f, f_value->text, record.frequency_hz)) return e;
  const JsonValue* b_value = member(*object, "b");
  if (!b_value) return FieldError{"b", "missing", ""};
  const auto* b = std::get_if<JsonArray>(&b_value->v);
  if (!b) return FieldError{"b", "must be an array of [re, im] pairs", b_value->text};
  if (b->size() != static_cast<std::size_t>(record.m + 1))
    return FieldError{"b",
                      "needs m + 1 = " + std::to_string(record.m + 1) + " pairs, got " +
                          std::to_string(b->size()),
                      ""};
  record.b.assign(record.m + 1, {});
  for (int j = 0; j <= record.m; ++j) {
    const std::string field = "b[" + std::to_string(j) + "]";
    const auto* pair = std::get_if<JsonArray>(&(*b)[j].v);
    if (!pair || pair->size() != 2)
      return FieldError{field, "must be a [re, im] pair", (*b)[j].text};
    double parts[2];
    for (int k = 0; k < 2; ++k) {
      const auto value = number_of(&(*pair)[k]);
      const std::string sub = field + "[" + std::to_string(k) + "]";
      if (!value) return FieldError{sub, "not a number", (*pair)[k].text};
      if (!std::isfinite(*value)) return FieldError{sub, "not finite", (*pair)[k].text};
      parts[k] = *value;
    }
    record.b[j] = {parts[0], parts[1]};
  }
  if (auto e = check_b0_real(record, "b[0][1]", (*b)[0].text)) return e;
  if (const JsonValue* id = member(*object, "id")) record.id_json = serialise_scalar(*id);
  return std::nullopt;
}

std::string trim(std::string_view s) {
  std::size_t a = 0, e = s.size();
  while (a < e && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (e > a && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return std::string(s.substr(a, e - a));
}

std::optional<double> parse_number(const std::string& text) {
  double value = 0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || ptr != last || first == last) return std::nullopt;
  return value;
}

std::optional<FieldError> parse_csv_record(std::string_view line, MomentRecord& record) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? line.npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  const auto m = parse_number(fields[0]);
  if (!m) return FieldError{"m", "not a number", fields[0]};
  if (auto e = check_m(*m, fields[0], record.m)) return e;
  const std::size_t expected = 2 + 2 * static_cast<std::size_t>(record.m + 1);
  if (fields.size() != expected)
    return FieldError{"(line)",
                      "m = " + std::to_string(record.m) + " needs " + std::to_string(expected) +
                          " comma-separated fields (m,f,re0,im0,...,re_m,im_m), got " +
                          std::to_string(fields.size()),
                      std::string(line)};
  const auto f = parse_number(fields[1]);
  if (!f) return FieldError{"f", "not a number", fields[1]};
  if (auto e = check_frequency(*f, fields[1], record.frequency_hz)) return e;
  record.b.assign(record.m + 1, {});
  for (int j = 0; j <= record.m; ++j) {
    double parts[2];
    for (int k = 0; k < 2; ++k) {
      const std::string& text = fields[2 + 2 * j + k];
      const std::string field = (k == 0 ? "re" : "im") + std::to_string(j);
      const auto value = parse_number(text);
      if (!value) return FieldError{field, "not a number", text};
      if (!std::isfinite(*value)) return FieldError{field, "not finite", text};
      parts[k] = *value;
    }
    record.b[j] = {parts[0], parts[1]};
  }
  if (auto e = check_b0_real(record, "im0", fields[3])) return e;
  return std::nullopt;
}

// ---- output ---------------------------------------------------------------------------------

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::string quoted(std::string_view s) {
  return "\"" + std::string(s) + "\"";
}

std::string solve_record(const MomentRecord& r, const MomentsOptions& options,
                         std::size_t line_number) {
  const std::span<const Complex<double>> b(r.b);
  std::ostringstream out;
  const auto levinson = core::levinson<double>(b);
  const auto eigen = core::min_eigen<double>(b);
  const double tolerance = 1e-12 * std::max(eigen.scale, 1e-300);
  const bool valid = eigen.lambda >= -tolerance && r.b[0].real() > 0;

  out << "{\"line\":" << line_number;
  if (!r.id_json.empty()) out << ",\"id\":" << r.id_json;
  out << ",\"m\":" << r.m << ",\"f\":" << number(r.frequency_hz)
      << ",\"valid\":" << (valid ? "true" : "false")
      << ",\"positive_definite\":" << (levinson.positive_definite ? "true" : "false")
      << ",\"lambda_min\":" << number(eigen.lambda);

  // Pisarenko (Theorem 2, Sec. 5.1): uniform part + returns; range of each return.
  const auto pis = core::pisarenko<double>(b);
  out << ",\"pisarenko\":{\"status\":" << quoted(core::to_string(pis.status))
      << ",\"uniform\":" << number(pis.uniform_lambda) << ",\"returns\":[";
  for (int k = 0; k < pis.count; ++k) {
    out << (k ? "," : "") << "{\"phase\":" << number(pis.phase[k])
        << ",\"range\":" << number(core::phase_to_range(pis.phase[k], r.frequency_hz))
        << ",\"weight\":" << number(pis.weight[k]) << "}";
  }
  out << "]";
  // Range = first return above the threshold; direct/indirect separation (Sec. 5.1).
  const auto first = core::pisarenko_range<double>(
      pis, {.relative_threshold = options.relative_threshold, .base_frequency_hz = r.frequency_hz});
  out << ",\"range\":" << number(first.range_m) << ",\"direct\":" << number(first.direct)
      << ",\"indirect\":" << number(first.indirect) << "}";

  // MESE on the (optionally biased) moments.
  std::vector<Complex<double>> biased(r.b);
  bool was_biased = false;
  if (options.bias && r.b[0].real() > 0) {
    was_biased = core::bias<double>(biased, options.relative_bias).changed;
  }
  const auto model = core::mese_prepare<double>(biased);
  // Range (Sec. 5.3): first local maximum above the threshold, exact variant (double).
  const auto peak = core::mese_range_exact(model, {.relative_threshold = options.relative_threshold,
                                                   .base_frequency_hz = r.frequency_hz});
  out << ",\"mese\":{\"status\":" << quoted(core::to_string(peak.status))
      << ",\"phase\":" << number(peak.phase_rad) << ",\"range\":" << number(peak.range_m)
      << ",\"peaks\":" << peak.peak_count << ",\"biased\":" << (was_biased ? "true" : "false")
      << "}";

  const PixelStatus overall = !valid && !was_biased ? PixelStatus::invalid_measurement
                              : r.b[0].real() <= 0  ? PixelStatus::no_signal
                              : was_biased          ? PixelStatus::biased
                                                    : PixelStatus::ok;
  out << ",\"status\":" << quoted(core::to_string(overall));

  if (options.density_samples > 0) {
    const int n = options.density_samples;
    out << ",\"density\":{\"phase_step\":" << number(core::kTwoPi / n) << ",\"values\":[";
    for (int i = 0; i < n; ++i)
      out << (i ? "," : "") << number(core::mese_density(model, core::kTwoPi * i / n));
    out << "]}";
  }
  out << "}";
  return out.str();
}

}  // namespace

int run_moments(const MomentsOptions& options, std::istream& in, const std::string& source,
                std::ostream& out, std::ostream& err) {
  int bad = 0;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string text = trim(line);
    if (text.empty() || text[0] == '#') continue;
    const bool json = options.format == "json" || (options.format == "auto" && text[0] == '{');
    if (!json && line_number == 1 && (text[0] == 'm' || text[0] == 'M')) continue;  // CSV header
    MomentRecord record;
    const auto error = json ? parse_json_record(text, record) : parse_csv_record(text, record);
    if (error) {
      ++bad;
      err << "moments: " << source << ":" << line_number << ": field '" << error->field
          << "': " << error->problem;
      if (!error->value.empty()) err << " (value '" << error->value << "')";
      err << "\n";
      continue;
    }
    out << solve_record(record, options, line_number) << "\n";
  }
  out.flush();
  return bad;
}

void add_moments_command(CLI::App& root) {
  auto options = std::make_shared<MomentsOptions>();
  CLI::App* command = root.add_subcommand(
      "moments",
      "Run the trigonometric-moment math (validity, λ_min, Pisarenko, MESE) on moment vectors, "
      "one pixel per line (JSON lines or CSV), printing one JSON line per pixel");
  command->add_option("input", options->input, "input file, or - for stdin")->capture_default_str();
  command->add_option("--format", options->format, "input format")
      ->check(CLI::IsMember({"auto", "json", "csv"}))
      ->capture_default_str();
  command
      ->add_option("--density", options->density_samples,
                   "also print N MESE density samples at phases 2πn/N")
      ->check(CLI::Range(0, 1 << 20));
  command
      ->add_option("--threshold", options->relative_threshold,
                   "relative threshold for the first return / peak")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command->add_option("--bias", options->relative_bias, "ε / b0 for MESE biasing (Sec. 4.3)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_flag("--no-bias{false}", options->bias, "do not bias before the MESE");
  command->callback([options]() {
    int bad = 0;
    if (options->input == "-") {
      bad = run_moments(*options, std::cin, "<stdin>", std::cout, std::cerr);
    } else {
      std::ifstream file(options->input);
      if (!file) {
        std::cerr << "moments: cannot open '" << options->input << "'\n";
        throw CLI::RuntimeError(2);
      }
      bad = run_moments(*options, file, options->input, std::cout, std::cerr);
    }
    if (bad > 0) {
      std::cerr << "moments: " << bad << " bad line(s)\n";
      throw CLI::RuntimeError(1);
    }
  });
}

}  // namespace tofpipe::cli
