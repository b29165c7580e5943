#include "tofpipe/runtime/parameters.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace tofpipe::runtime {
namespace {

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return std::string(text.substr(first, last - first + 1));
}

bool parse_integer(std::string_view text, std::int64_t& out) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  const auto* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc{} && ptr == end && !text.empty();
}

bool parse_real(std::string_view text, double& out) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  const auto* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  // NaN and infinity are never valid parameter values: they would leak into the frame path.
  return ec == std::errc{} && ptr == end && !text.empty() && std::isfinite(out);
}

}  // namespace

ParameterSet::ParameterSet(std::string node_name, Origin node_origin,
                           std::map<std::string, RawParameter, std::less<>> values)
    : node_name_(std::move(node_name)),
      node_origin_(std::move(node_origin)),
      values_(std::move(values)) {}

const RawParameter* ParameterSet::begin_declaration(std::string_view name) {
  if (sealed_) {
    throw std::logic_error(
        fmt::format("node '{}': parameter '{}' declared after the parameters "
                    "were sealed (declare all parameters before topics)",
                    node_name_, name));
  }
  const bool duplicate = std::any_of(declarations_.begin(), declarations_.end(),
                                     [&](const ParameterDeclaration& d) { return d.name == name; });
  if (duplicate) {
    throw std::logic_error(
        fmt::format("node '{}': parameter '{}' declared twice", node_name_, name));
  }
  const auto it = values_.find(name);
  return it == values_.end() ? nullptr : &it->second;
}

void ParameterSet::fail(const RawParameter& raw, std::string_view name,
                        const std::string& what) const {
  throw ConfigError(fmt::format("{}: node '{}': parameter '{}' = '{}' {}", raw.origin.to_string(),
                                node_name_, name, raw.text, what));
}

std::int64_t ParameterSet::declare_integer(std::string_view name, std::int64_t default_value,
                                           std::string_view unit, std::int64_t min_value,
                                           std::int64_t max_value, std::string_view description) {
  const RawParameter* raw = begin_declaration(name);
  std::int64_t value = default_value;
  const std::string unit_suffix = unit.empty() ? "" : fmt::format(" {}", unit);
  if (raw != nullptr) {
    if (!parse_integer(trim(raw->text), value)) fail(*raw, name, "is not an integer");
    if (value < min_value || value > max_value) {
      fail(*raw, name,
           fmt::format("is out of range [{}, {}]{}", min_value, max_value, unit_suffix));
    }
  }
  declarations_.push_back({std::string(name), "int", std::to_string(default_value),
                           std::to_string(value), std::string(unit),
                           fmt::format("[{}, {}]", min_value, max_value), std::string(description),
                           raw != nullptr});
  return value;
}

double ParameterSet::declare_real(std::string_view name, double default_value,
                                  std::string_view unit, double min_value, double max_value,
                                  std::string_view description) {
  const RawParameter* raw = begin_declaration(name);
  double value = default_value;
  const std::string unit_suffix = unit.empty() ? "" : fmt::format(" {}", unit);
  if (raw != nullptr) {
    if (!parse_real(trim(raw->text), value)) fail(*raw, name, "is not a finite number");
    if (value < min_value || value > max_value) {
      fail(*raw, name,
           fmt::format("is out of range [{}, {}]{}", min_value, max_value, unit_suffix));
    }
  }
  declarations_.push_back({std::string(name), "double", fmt::format("{}", default_value),
                           fmt::format("{}", value), std::string(unit),
                           fmt::format("[{}, {}]", min_value, max_value), std::string(description),
                           raw != nullptr});
  return value;
}

bool ParameterSet::declare_bool(std::string_view name, bool default_value,
                                std::string_view description) {
  const RawParameter* raw = begin_declaration(name);
  bool value = default_value;
  if (raw != nullptr) {
    const std::string text = trim(raw->text);
    if (text == "true" || text == "True" || text == "TRUE") {
      value = true;
    } else if (text == "false" || text == "False" || text == "FALSE") {
      value = false;
    } else {
      fail(*raw, name, "is not a boolean (true or false)");
    }
  }
  declarations_.push_back({std::string(name), "bool", default_value ? "true" : "false",
                           value ? "true" : "false", "", "", std::string(description),
                           raw != nullptr});
  return value;
}

std::string ParameterSet::declare_string(std::string_view name, std::string_view default_value,
                                         std::string_view description,
                                         const std::vector<std::string>& choices) {
  const RawParameter* raw = begin_declaration(name);
  std::string value(default_value);
  if (raw != nullptr) {
    value = raw->text;
    if (!choices.empty() && std::find(choices.begin(), choices.end(), value) == choices.end()) {
      fail(*raw, name, fmt::format("is not one of: {}", fmt::join(choices, ", ")));
    }
  }
  declarations_.push_back({std::string(name), "string", std::string(default_value), value, "",
                           choices.empty() ? "" : fmt::format("{{{}}}", fmt::join(choices, ", ")),
                           std::string(description), raw != nullptr});
  return value;
}

std::vector<double> ParameterSet::declare_number_list(
    std::string_view name, const std::vector<double>& default_value, std::string_view unit,
    double min_value, double max_value, std::string_view description, std::size_t min_count,
    std::size_t max_count, bool integral) {
  const RawParameter* raw = begin_declaration(name);
  std::vector<double> values = default_value;
  const std::string unit_suffix = unit.empty() ? "" : fmt::format(" {}", unit);
  if (raw != nullptr) {
    values.clear();
    std::string text = trim(raw->text);
    if (text.size() >= 2 && text.front() == '[' && text.back() == ']') {
      text = text.substr(1, text.size() - 2);
    }
    std::size_t index = 0;
    std::string_view rest = text;
    while (!trim(rest).empty()) {
      const auto comma = rest.find(',');
      const std::string element = trim(rest.substr(0, comma));
      ++index;
      double value = 0.0;
      std::int64_t integer = 0;
      if (integral) {
        if (!parse_integer(element, integer)) {
          fail(*raw, name, fmt::format("element {} '{}' is not an integer", index, element));
        }
        value = static_cast<double>(integer);
      } else if (!parse_real(element, value)) {
        fail(*raw, name, fmt::format("element {} '{}' is not a finite number", index, element));
      }
      if (value < min_value || value > max_value) {
        fail(*raw, name,
             fmt::format("element {} '{}' is out of range [{}, {}]{}", index, element, min_value,
                         max_value, unit_suffix));
      }
      values.push_back(value);
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    if (values.size() < min_count || values.size() > max_count) {
      fail(*raw, name,
           fmt::format("has {} elements; it needs {}..{}", values.size(), min_count, max_count));
    }
  }
  declarations_.push_back(
      {std::string(name), integral ? "int list" : "double list",
       fmt::format("[{}]", fmt::join(default_value, ", ")),
       fmt::format("[{}]", fmt::join(values, ", ")), std::string(unit),
       fmt::format("[{}, {}] x {}..{}", min_value, max_value, min_count, max_count),
       std::string(description), raw != nullptr});
  return values;
}

void ParameterSet::seal() {
  if (sealed_) return;
  sealed_ = true;
  for (const auto& [name, raw] : values_) {
    const bool declared =
        std::any_of(declarations_.begin(), declarations_.end(),
                    [&](const ParameterDeclaration& d) { return d.name == name; });
    if (!declared) {
      std::vector<std::string> known;
      for (const auto& d : declarations_) known.push_back(d.name);
      throw ConfigError(
          fmt::format("{}: node '{}': unknown parameter '{}' = '{}' (this node declares: {})",
                      raw.origin.to_string(), node_name_, name, raw.text,
                      known.empty() ? std::string("no parameters")
                                    : fmt::format("{}", fmt::join(known, ", "))));
    }
  }
}

}  // namespace tofpipe::runtime
