// Typed, validated node parameters (ROS 2 style "declare, then read").
//
// The launcher hands a node its `params:` map from the launch file; the node declares every
// parameter it understands, with a default, a unit, a range and a description. Declaring returns
// the value to use. After the last declaration the set is sealed: a parameter the launch file gave
// but the node never declared is an error, as is a value of the wrong type or out of range. Every
// error names the launch file and line, the node, the parameter and the value.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "tofpipe/runtime/config_error.hpp"

namespace tofpipe::runtime {

/// One value as the launch file (or `-p name:=value`) gave it: the scalar text and its origin.
struct RawParameter {
  std::string text;
  Origin origin;
};

/// What a node declared, for `--help`-style listings and the docs.
struct ParameterDeclaration {
  std::string name;
  std::string type;  ///< "int", "double", "bool", "string"
  std::string default_value;
  std::string value;  ///< the value in effect
  std::string unit;   ///< e.g. "Hz", "ms", "" when dimensionless
  std::string range;  ///< "[0.1, 1000]" or "" when unbounded
  std::string description;
  bool from_launch_file = false;
};

class ParameterSet {
 public:
  ParameterSet() = default;
  /// node_name and node_origin go into error messages: "launch/demo.yaml:12: node 'talker': ...".
  ParameterSet(std::string node_name, Origin node_origin,
               std::map<std::string, RawParameter, std::less<>> values);

  /// A number in [min_value, max_value]; unit in [] brackets of the docs, e.g. "Hz".
  template <class T>
  requires(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) T
      declare(std::string_view name, T default_value, std::string_view unit, T min_value,
              T max_value, std::string_view description) {
    if constexpr (std::is_integral_v<T>) {
      return static_cast<T>(declare_integer(name, static_cast<std::int64_t>(default_value), unit,
                                            static_cast<std::int64_t>(min_value),
                                            static_cast<std::int64_t>(max_value), description));
    } else {
      return static_cast<T>(declare_real(name, static_cast<double>(default_value), unit,
                                         static_cast<double>(min_value),
                                         static_cast<double>(max_value), description));
    }
  }
  bool declare_bool(std::string_view name, bool default_value, std::string_view description);
  /// A string; when `choices` is non-empty the value must be one of them.
  std::string declare_string(std::string_view name, std::string_view default_value,
                             std::string_view description,
                             const std::vector<std::string>& choices = {});

  /// A list of numbers, each in [min_value, max_value], with min_count..max_count elements. The
  /// launch file gives a YAML list (`frequencies_hz: [20e6, 40e6]`; `-p f:=[1,2]` by hand) or a
  /// single number (a one-element list).
  template <class T>
  requires(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) std::vector<T> declare_list(
      std::string_view name, const std::vector<T>& default_value, std::string_view unit,
      T min_value, T max_value, std::string_view description, std::size_t min_count = 1,
      std::size_t max_count = 64) {
    std::vector<double> defaults(default_value.begin(), default_value.end());
    const std::vector<double> values = declare_number_list(
        name, defaults, unit, static_cast<double>(min_value), static_cast<double>(max_value),
        description, min_count, max_count, std::is_integral_v<T>);
    return std::vector<T>(values.begin(), values.end());
  }

  /// Ends the declarations: any given-but-undeclared parameter throws ConfigError (listing the
  /// declared ones). Declaring after sealing is a programming error and throws std::logic_error.
  void seal();
  bool sealed() const noexcept { return sealed_; }

  const std::vector<ParameterDeclaration>& declarations() const noexcept { return declarations_; }
  const std::string& node_name() const noexcept { return node_name_; }

 private:
  std::int64_t declare_integer(std::string_view name, std::int64_t default_value,
                               std::string_view unit, std::int64_t min_value,
                               std::int64_t max_value, std::string_view description);
  double declare_real(std::string_view name, double default_value, std::string_view unit,
                      double min_value, double max_value, std::string_view description);
  std::vector<double> declare_number_list(std::string_view name,
                                          const std::vector<double>& default_value,
                                          std::string_view unit, double min_value, double max_value,
                                          std::string_view description, std::size_t min_count,
                                          std::size_t max_count, bool integral);
  const RawParameter* begin_declaration(std::string_view name);
  [[noreturn]] void fail(const RawParameter& raw, std::string_view name,
                         const std::string& what) const;

  std::string node_name_;
  Origin node_origin_;
  std::map<std::string, RawParameter, std::less<>> values_;
  std::vector<ParameterDeclaration> declarations_;
  bool sealed_ = false;
};

}  // namespace tofpipe::runtime
