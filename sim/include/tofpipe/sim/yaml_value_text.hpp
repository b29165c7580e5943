// How a value from a YAML file is shown in an error message, the "(value: …)" part of
// "<file>: <field path>: <problem> (value: <value>)": one description for every loader of YAML
// input (the scene loader here, the bench suite loader in bench/suite). Garbage input must not
// put control bytes or a megabyte of text into a message.
#pragma once

#include <string>
#include <string_view>

namespace YAML {
class Node;  // yaml-cpp stays out of the public headers (only the .cpp includes it)
}

namespace tofpipe::sim {

/// `text` in double quotes, control bytes (< 0x20, 0x7f) as '?', cut after 80 bytes with "...":
/// quote_value("steel") == "\"steel\"".
std::string quote_value(std::string_view text);

/// A YAML node for a message: a scalar as quote_value of its text, otherwise "a list",
/// "a mapping", "empty" (null) or "undefined" (a key that is not there).
std::string describe_yaml_value(const YAML::Node& node);

}  // namespace tofpipe::sim
