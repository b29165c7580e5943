// Scene files: YAML -> Scene (scene.hpp), then validation. Key names equal the field names of
// scene.hpp (SI units, the unit in the name: _hz, _s, _m, _mps, _radps, _deg, _rad, _ppm), so an
// error path like cameras[0].capture.order is both the YAML path and the C++ member. Format and
// every key with its default: docs/sim-scenes.md.
#include "tofpipe/sim/scene_loader.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/sim/sensor_model.hpp"
#include "tofpipe/sim/yaml_value_text.hpp"

namespace tofpipe::sim {
namespace {

namespace fs = std::filesystem;
using Limits = msgs::Limits;

// ---------------------------------------------------------------------------------------------
// Messages: "<file>: <path>: <problem> (value: <value>)".

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) {
    if (!out.empty()) out += ", ";
    out += item;
  }
  return out;
}

[[noreturn]] void fail(const std::string& source, const std::string& path,
                       const std::string& problem, const std::string& value = {}) {
  std::string message = source + ": ";
  if (!path.empty()) message += path + ": ";
  message += problem;
  if (!value.empty()) message += " (value: " + value + ")";
  throw SceneError(message);
}

/// Levenshtein distance, for "did you mean" on misspelt keys.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// A hint for a key written in another unit than the file format's (e.g. base_frequency_mhz).
std::string unit_hint(const std::string& key, const std::vector<std::string>& known) {
  struct Alias {
    const char* suffix;
    const char* si_suffix;
    const char* factor;
    const char* unit;
  };
  static constexpr Alias kAliases[] = {
      {"_mhz", "_hz", "1e6", "MHz"},
      {"_khz", "_hz", "1e3", "kHz"},
      {"_ghz", "_hz", "1e9", "GHz"},
      {"_ms", "_s", "1e-3", "ms"},
      {"_us", "_s", "1e-6", "us"},
      {"_ns", "_s", "1e-9", "ns"},
      {"_mm", "_m", "1e-3", "mm"},
      {"_cm", "_m", "1e-2", "cm"},
      {"_km", "_m", "1e3", "km"},
      {"_deg", "_rad", "pi/180", "degrees"},
      {"_rad", "_deg", "180/pi", "radians"},
      {"_rpm", "_radps", "2pi/60", "rev/min"},
      {"_rps", "_radps", "2pi", "rev/s"},
      {"_kmh", "_mps", "1/3.6", "km/h"},
      {"_ke", "_electrons", "1e3", "ke"},
  };
  for (const auto& alias : kAliases) {
    const std::string_view suffix = alias.suffix;
    if (key.size() <= suffix.size() ||
        key.compare(key.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string stem = key.substr(0, key.size() - suffix.size());
    for (const auto& candidate : known) {
      if (candidate == stem + alias.si_suffix || candidate.rfind(stem + "_", 0) == 0)
        return "; units are fixed per key: write " + candidate + " (multiply by " + alias.factor +
               " if the value was in " + alias.unit + ")";
    }
  }
  std::string best;
  std::size_t best_distance = 3;
  for (const auto& candidate : known) {
    const std::size_t distance = edit_distance(key, candidate);
    if (distance < best_distance) best_distance = distance, best = candidate;
  }
  return best.empty() ? std::string{} : "; did you mean " + best + "?";
}

// ---------------------------------------------------------------------------------------------
// Reading nodes.

struct Context {
  std::string source;
  fs::path base_directory;
};

bool is_finite_number(double v) {
  return std::isfinite(v);
}

/// A YAML mapping whose keys must all be known; reads typed values with defaults.
class MapReader {
 public:
  MapReader(const Context& context, const YAML::Node& node, std::string path,
            std::vector<std::string> known)
      : context_(context), node_(node), path_(std::move(path)), known_(std::move(known)) {
    if (!node_.IsMap())
      fail(context_.source, path_.empty() ? "(top level)" : path_, "expected a mapping",
           describe_yaml_value(node_));
    std::set<std::string> seen;
    for (const auto& entry : node_) {
      if (!entry.first.IsScalar())
        fail(context_.source, path_, "keys must be plain names", describe_yaml_value(entry.first));
      const std::string key = entry.first.Scalar();
      if (std::find(known_.begin(), known_.end(), key) == known_.end())
        fail(context_.source, child(key),
             "unknown key (known: " + join(known_) + ")" + unit_hint(key, known_));
      if (!seen.insert(key).second) fail(context_.source, child(key), "duplicate key");
    }
  }

  std::string child(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  bool has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node node(const std::string& key) const { return node_[key]; }
  const Context& context() const { return context_; }
  const std::string& path() const { return path_; }

  YAML::Node required(const std::string& key) const {
    const YAML::Node value = node_[key];
    if (!value) fail(context_.source, child(key), "missing (required)");
    return value;
  }

  double number(const std::string& key, double fallback) const {
    return has(key) ? parse_number(node_[key], child(key)) : fallback;
  }
  std::int64_t integer(const std::string& key, std::int64_t fallback, std::int64_t low,
                       std::int64_t high) const {
    return has(key) ? parse_integer(node_[key], child(key), low, high) : fallback;
  }
  std::uint32_t count(const std::string& key, std::uint32_t fallback) const {
    return static_cast<std::uint32_t>(
        integer(key, fallback, 0, std::numeric_limits<std::uint32_t>::max()));
  }
  bool boolean(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    const std::string text = scalar(node_[key], child(key));
    if (text == "true" || text == "True" || text == "yes" || text == "on") return true;
    if (text == "false" || text == "False" || text == "no" || text == "off") return false;
    fail(context_.source, child(key), "expected true or false", quote_value(text));
  }
  std::string text(const std::string& key, const std::string& fallback) const {
    return has(key) ? scalar(node_[key], child(key)) : fallback;
  }
  glm::dvec3 vec3(const std::string& key, glm::dvec3 fallback) const {
    return has(key) ? parse_vec3(node_[key], child(key)) : fallback;
  }

  template <typename Enum>
  Enum choice(const std::string& key, Enum fallback,
              std::initializer_list<std::pair<const char*, Enum>> names) const {
    if (!has(key)) return fallback;
    const std::string value = scalar(node_[key], child(key));
    std::vector<std::string> listed;
    for (const auto& [name, e] : names) {
      if (value == name) return e;
      listed.emplace_back(name);
    }
    fail(context_.source, child(key), "unknown value (known: " + join(listed) + ")",
         quote_value(value));
  }

  std::string scalar(const YAML::Node& value, const std::string& path) const {
    if (!value.IsScalar())
      fail(context_.source, path, "expected a single value", describe_yaml_value(value));
    return value.Scalar();
  }

  double parse_number(const YAML::Node& value, const std::string& path) const {
    std::string text = scalar(value, path);
    std::string_view digits = text;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
    double parsed = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), parsed);
    if (error != std::errc{} || end != digits.data() + digits.size() || digits.empty())
      fail(context_.source, path, "expected a number", quote_value(text));
    if (!is_finite_number(parsed))
      fail(context_.source, path, "must be a finite number", quote_value(text));
    return parsed;
  }

  std::int64_t parse_integer(const YAML::Node& value, const std::string& path, std::int64_t low,
                             std::int64_t high) const {
    std::string text = scalar(value, path);
    std::string_view digits = text;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
    std::int64_t parsed = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), parsed);
    if (error != std::errc{} || end != digits.data() + digits.size() || digits.empty())
      fail(context_.source, path, "expected an integer", quote_value(text));
    if (parsed < low || parsed > high)
      fail(context_.source, path, "must be in " + std::to_string(low) + ".." + std::to_string(high),
           quote_value(text));
    return parsed;
  }

  glm::dvec3 parse_vec3(const YAML::Node& value, const std::string& path) const {
    if (!value.IsSequence() || value.size() != 3)
      fail(context_.source, path, "expected a list of three numbers [x, y, z]",
           describe_yaml_value(value));
    glm::dvec3 out;
    for (std::size_t i = 0; i < 3; ++i)
      out[static_cast<glm::length_t>(i)] =
          parse_number(value[i], path + "[" + std::to_string(i) + "]");
    return out;
  }

 private:
  const Context& context_;
  YAML::Node node_;
  std::string path_;
  std::vector<std::string> known_;
};

/// Visits a list (absent = empty); `visit(node, path, index)`.
template <typename Visit>
void for_each_item(const Context& context, const YAML::Node& list, const std::string& path,
                   Visit&& visit) {
  if (!list || list.IsNull()) return;
  if (!list.IsSequence()) fail(context.source, path, "expected a list", describe_yaml_value(list));
  for (std::size_t i = 0; i < list.size(); ++i)
    visit(list[i], path + "[" + std::to_string(i) + "]", i);
}

// ---------------------------------------------------------------------------------------------
// Poses.

enum class PoseOwner { camera, light, object };

glm::dquat rotation_from_axes(glm::dvec3 x, glm::dvec3 y, glm::dvec3 z) {
  return glm::normalize(glm::quat_cast(glm::dmat3(x, y, z)));
}

glm::dvec3 default_up(glm::dvec3 axis) {
  return std::abs(glm::dot(axis, glm::dvec3(0, 0, 1))) > 0.99 ? glm::dvec3(0, 1, 0)
                                                              : glm::dvec3(0, 0, 1);
}

/// pose: {position, orientation_xyzw | look_at [+ up] | normal [+ up] (objects)}.
/// Cameras: look_at is the optical z axis, `up` the image's up (optical −y): x = z × up, y = z × x.
/// Lights and objects: look_at / normal is the local z axis, `up` the local +y (projected).
Pose parse_pose(const Context& context, const YAML::Node& node, const std::string& path,
                PoseOwner owner) {
  std::vector<std::string> known = {"position", "orientation_xyzw", "look_at", "up"};
  if (owner == PoseOwner::object) known.push_back("normal");
  const MapReader map(context, node, path, known);
  Pose pose;
  pose.position = map.vec3("position", glm::dvec3(0.0));
  const int given =
      int(map.has("orientation_xyzw")) + int(map.has("look_at")) + int(map.has("normal"));
  if (given > 1)
    fail(context.source, path,
         "give only one of orientation_xyzw, look_at" +
             std::string(owner == PoseOwner::object ? ", normal" : ""));
  if (map.has("up") && (given == 0 || map.has("orientation_xyzw")))
    fail(context.source, map.child("up"), "up needs look_at or normal");
  if (map.has("orientation_xyzw")) {
    const YAML::Node q = map.node("orientation_xyzw");
    const std::string qpath = map.child("orientation_xyzw");
    if (!q.IsSequence() || q.size() != 4)
      fail(context.source, qpath, "expected a list of four numbers [x, y, z, w]",
           describe_yaml_value(q));
    double v[4];
    for (std::size_t i = 0; i < 4; ++i)
      v[i] = map.parse_number(q[i], qpath + "[" + std::to_string(i) + "]");
    const glm::dquat quat(v[3], v[0], v[1], v[2]);
    const double norm = glm::length(quat);
    // Hand-written quaternions carry rounded digits: accept 1 % and normalise.
    if (!(std::abs(norm - 1.0) <= 0.01))
      fail(context.source, qpath, "not a unit quaternion (norm " + format_number(norm) + ")",
           "[" + format_number(v[0]) + ", " + format_number(v[1]) + ", " + format_number(v[2]) +
               ", " + format_number(v[3]) + "]");
    pose.orientation = quat / norm;
    return pose;
  }
  glm::dvec3 axis;
  std::string axis_path;
  if (map.has("look_at")) {
    axis_path = map.child("look_at");
    axis = map.vec3("look_at", {}) - pose.position;
  } else if (map.has("normal")) {
    axis_path = map.child("normal");
    axis = map.vec3("normal", {});
  } else {
    return pose;  // identity orientation
  }
  const double length = glm::length(axis);
  if (!(length > 1e-9))
    fail(context.source, axis_path,
         map.has("look_at") ? "look_at equals position (no direction)" : "zero normal");
  axis /= length;
  glm::dvec3 up = map.has("up") ? map.vec3("up", {}) : default_up(axis);
  const double up_length = glm::length(up);
  if (!(up_length > 1e-9)) fail(context.source, map.child("up"), "zero up vector");
  up /= up_length;
  if (std::abs(glm::dot(up, axis)) > 0.9999)
    fail(context.source, map.child("up"),
         "up is parallel to the " + std::string(map.has("look_at") ? "view direction" : "normal"));
  if (owner == PoseOwner::camera) {
    const glm::dvec3 x = glm::normalize(glm::cross(axis, up));
    const glm::dvec3 y = glm::cross(axis, x);
    pose.orientation = rotation_from_axes(x, y, axis);
  } else {
    const glm::dvec3 y = glm::normalize(up - glm::dot(up, axis) * axis);
    const glm::dvec3 x = glm::cross(y, axis);
    pose.orientation = rotation_from_axes(x, y, axis);
  }
  return pose;
}

Motion parse_motion(const Context& context, const YAML::Node& node, const std::string& path) {
  const MapReader map(context, node, path, {"velocity_mps", "angular_velocity_radps", "pivot"});
  Motion motion;
  motion.velocity_mps = map.vec3("velocity_mps", motion.velocity_mps);
  motion.angular_velocity_radps = map.vec3("angular_velocity_radps", motion.angular_velocity_radps);
  motion.pivot = map.vec3("pivot", motion.pivot);
  return motion;
}

// ---------------------------------------------------------------------------------------------
// Cameras.

WaveformSpec parse_waveform(const Context& context, const YAML::Node& node,
                            const std::string& path) {
  const MapReader map(context, node, path, {"shape", "harmonics", "duty_cycle"});
  WaveformSpec spec;
  spec.shape = map.choice("shape", spec.shape,
                          {{"sine", WaveformShape::sine},
                           {"square", WaveformShape::square},
                           {"triangle", WaveformShape::triangle}});
  spec.harmonics = map.count("harmonics", spec.harmonics);
  spec.duty_cycle = map.number("duty_cycle", spec.duty_cycle);
  return spec;
}

SensorSpec parse_sensor(const Context& context, const YAML::Node& node, const std::string& path) {
  const MapReader map(
      context, node, path,
      {"light_waveform", "sensor_waveform", "electrons_per_unit_per_s", "ambient_electrons_per_s",
       "full_well_electrons", "conversion_gain_e_per_dn", "read_noise_electrons", "black_level_dn",
       "adc_bits", "shot_noise", "fpn_phase_rad", "fpn_amplitude", "fpn_correlation_px",
       "thermal_drift_rad_per_s", "thermal_drift_tau_s", "outlier_probability", "clock_offset_ppm",
       "fpn_seed"});
  SensorSpec s;
  if (map.has("light_waveform"))
    s.light_waveform =
        parse_waveform(context, map.node("light_waveform"), map.child("light_waveform"));
  if (map.has("sensor_waveform"))
    s.sensor_waveform =
        parse_waveform(context, map.node("sensor_waveform"), map.child("sensor_waveform"));
  s.electrons_per_unit_per_s = map.number("electrons_per_unit_per_s", s.electrons_per_unit_per_s);
  s.ambient_electrons_per_s = map.number("ambient_electrons_per_s", s.ambient_electrons_per_s);
  s.full_well_electrons = map.number("full_well_electrons", s.full_well_electrons);
  s.conversion_gain_e_per_dn = map.number("conversion_gain_e_per_dn", s.conversion_gain_e_per_dn);
  s.read_noise_electrons = map.number("read_noise_electrons", s.read_noise_electrons);
  s.black_level_dn = map.number("black_level_dn", s.black_level_dn);
  s.adc_bits = map.count("adc_bits", s.adc_bits);
  s.shot_noise = map.boolean("shot_noise", s.shot_noise);
  s.fpn_phase_rad = map.number("fpn_phase_rad", s.fpn_phase_rad);
  s.fpn_amplitude = map.number("fpn_amplitude", s.fpn_amplitude);
  s.fpn_correlation_px = map.number("fpn_correlation_px", s.fpn_correlation_px);
  s.thermal_drift_rad_per_s = map.number("thermal_drift_rad_per_s", s.thermal_drift_rad_per_s);
  s.thermal_drift_tau_s = map.number("thermal_drift_tau_s", s.thermal_drift_tau_s);
  s.outlier_probability = map.number("outlier_probability", s.outlier_probability);
  s.clock_offset_ppm = map.number("clock_offset_ppm", s.clock_offset_ppm);
  s.fpn_seed =
      static_cast<std::uint64_t>(map.integer("fpn_seed", static_cast<std::int64_t>(s.fpn_seed), 0,
                                             std::numeric_limits<std::int64_t>::max()));
  return s;
}

CaptureSpec parse_capture(const Context& context, const YAML::Node& node, const std::string& path) {
  const MapReader map(
      context, node, path,
      {"base_frequency_hz", "order", "exposure_s", "frame_rate_hz", "phase_scheme", "phase_steps",
       "zeroth_moment", "zeroth_frequency_hz", "takes", "heterodyne_cycles"});
  CaptureSpec c;
  c.base_frequency_hz = map.number("base_frequency_hz", c.base_frequency_hz);
  c.order = map.count("order", c.order);
  c.exposure_s = map.number("exposure_s", c.exposure_s);
  c.frame_rate_hz = map.number("frame_rate_hz", c.frame_rate_hz);
  c.phase_scheme = map.choice("phase_scheme", c.phase_scheme,
                              {{"single", PhaseScheme::single},
                               {"harmonic_cancellation", PhaseScheme::harmonic_cancellation},
                               {"arccos", PhaseScheme::arccos}});
  c.phase_steps = map.count("phase_steps", c.phase_steps);
  c.zeroth_moment = map.choice("zeroth_moment", c.zeroth_moment,
                               {{"low_frequency", ZerothMoment::low_frequency},
                                {"unmodulated", ZerothMoment::unmodulated},
                                {"estimated", ZerothMoment::estimated}});
  c.zeroth_frequency_hz = map.number("zeroth_frequency_hz", c.zeroth_frequency_hz);
  c.takes = map.count("takes", c.takes);
  c.heterodyne_cycles = static_cast<std::int32_t>(map.integer(
      "heterodyne_cycles", c.heterodyne_cycles, std::numeric_limits<std::int32_t>::min(),
      std::numeric_limits<std::int32_t>::max()));
  return c;
}

CameraSpec parse_camera(const Context& context, const YAML::Node& node, const std::string& path,
                        std::size_t index) {
  const MapReader map(context, node, path,
                      {"name", "sensor_id", "width", "height", "intrinsics", "pose", "motion",
                       "limits", "sensor", "capture"});
  CameraSpec camera;
  camera.name = map.text("name", "camera" + std::to_string(index));
  camera.sensor_id = map.count("sensor_id", static_cast<std::uint32_t>(index));
  camera.width = map.count("width", camera.width);
  camera.height = map.count("height", camera.height);
  if (map.has("intrinsics")) {
    const MapReader in(context, map.node("intrinsics"), map.child("intrinsics"),
                       {"fx", "fy", "cx", "cy", "fov_deg"});
    camera.intrinsics.fx = in.number("fx", 0.0);
    camera.intrinsics.fy = in.number("fy", 0.0);
    camera.intrinsics.cx = in.number("cx", 0.0);
    camera.intrinsics.cy = in.number("cy", 0.0);
    camera.intrinsics.fov_deg = in.number("fov_deg", camera.intrinsics.fov_deg);
  }
  if (map.has("pose"))
    camera.pose = parse_pose(context, map.node("pose"), map.child("pose"), PoseOwner::camera);
  if (map.has("motion"))
    camera.motion = parse_motion(context, map.node("motion"), map.child("motion"));
  if (map.has("limits")) {
    const MapReader lim(context, map.node("limits"), map.child("limits"),
                        {"light_min_hz", "light_max_hz", "sensor_max_hz"});
    camera.limits.light_min_hz = lim.number("light_min_hz", camera.limits.light_min_hz);
    camera.limits.light_max_hz = lim.number("light_max_hz", camera.limits.light_max_hz);
    camera.limits.sensor_max_hz = lim.number("sensor_max_hz", camera.limits.sensor_max_hz);
  }
  if (map.has("sensor"))
    camera.sensor = parse_sensor(context, map.node("sensor"), map.child("sensor"));
  if (map.has("capture"))
    camera.capture = parse_capture(context, map.node("capture"), map.child("capture"));
  return camera;
}

// ---------------------------------------------------------------------------------------------
// Name references.

/// Index of `name` among `names`, or a SceneError listing the known ones.
std::size_t resolve(const Context& context, const std::string& path, const std::string& what,
                    const std::string& name, const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return i;
  fail(context.source, path,
       "unknown " + what + " " + quote_value(name) +
           " (known: " + (names.empty() ? "none" : join(names)) + ")");
}

template <typename Spec>
std::vector<std::string> names_of(const std::vector<Spec>& specs) {
  std::vector<std::string> names;
  for (const auto& spec : specs) names.push_back(spec.name);
  return names;
}

// ---------------------------------------------------------------------------------------------
// The rest of the scene.

LightSpec parse_light(const Context& context, const YAML::Node& node, const std::string& path,
                      std::size_t index, const std::vector<std::string>& cameras) {
  const MapReader map(context, node, path,
                      {"name", "device", "colocated", "pose", "power", "beam_half_angle_deg"});
  LightSpec light;
  light.name = map.text("name", "light" + std::to_string(index));
  if (map.has("device")) {
    const YAML::Node device = map.node("device");
    if (device.IsNull()) {
      light.device = -1;
    } else {
      const std::string name = map.scalar(device, map.child("device"));
      light.device = name == "none" ? -1
                                    : static_cast<std::int32_t>(resolve(
                                          context, map.child("device"), "camera", name, cameras));
    }
  } else if (cameras.size() > 1) {
    fail(context.source, map.child("device"),
         "missing: name the camera that modulates this light (known: " + join(cameras) +
             ") or none");
  } else {
    light.device = 0;
  }
  // A light with a pose is placed; one without is at its camera (the usual ToF arrangement).
  light.colocated = map.boolean("colocated", !map.has("pose"));
  if (map.has("pose")) {
    if (light.colocated)
      fail(context.source, map.child("pose"),
           "a colocated light takes no pose (set colocated: false)");
    light.pose = parse_pose(context, map.node("pose"), map.child("pose"), PoseOwner::light);
  } else if (!light.colocated) {
    fail(context.source, map.child("pose"), "missing: a light with colocated: false needs a pose");
  }
  if (light.colocated && light.device < 0)
    fail(context.source, map.child("colocated"),
         "an unmodulated lamp (device: none) has no camera to sit at: give it a pose");
  light.power = map.number("power", light.power);
  light.beam_half_angle_deg = map.number("beam_half_angle_deg", light.beam_half_angle_deg);
  return light;
}

MaterialSpec parse_material(const Context& context, const YAML::Node& node,
                            const std::string& path) {
  const MapReader map(context, node, path,
                      {"name", "kind", "albedo", "reflectance", "roughness_rad", "subsurface"});
  MaterialSpec material;
  material.name = map.scalar(map.required("name"), map.child("name"));
  material.kind =
      map.choice("kind", material.kind,
                 {{"lambertian", MaterialKind::lambertian}, {"mirror", MaterialKind::mirror}});
  material.albedo = map.number("albedo", material.albedo);
  material.reflectance = map.number("reflectance", material.reflectance);
  material.roughness_rad = map.number("roughness_rad", material.roughness_rad);
  if (map.has("subsurface")) {
    const MapReader sub(context, map.node("subsurface"), map.child("subsurface"),
                        {"sigma_m", "decay_m"});
    material.subsurface = SubsurfaceSpec{sub.number("sigma_m", 0.0), sub.number("decay_m", 0.0)};
  }
  return material;
}

ObjectSpec parse_object(const Context& context, const YAML::Node& node, const std::string& path,
                        std::size_t index, const std::vector<std::string>& materials) {
  const MapReader map(context, node, path,
                      {"name", "shape", "material", "pose", "size", "radius", "motion"});
  ObjectSpec object;
  object.name = map.text("name", "object" + std::to_string(index));
  object.shape = map.choice("shape", object.shape,
                            {{"plane", ShapeKind::plane},
                             {"rectangle", ShapeKind::rectangle},
                             {"box", ShapeKind::box},
                             {"sphere", ShapeKind::sphere}});
  if (!map.has("shape")) map.required("shape");
  const std::string material = map.scalar(map.required("material"), map.child("material"));
  object.material = static_cast<std::uint32_t>(
      resolve(context, map.child("material"), "material", material, materials));
  if (map.has("pose"))
    object.pose = parse_pose(context, map.node("pose"), map.child("pose"), PoseOwner::object);
  if (map.has("size")) {
    const YAML::Node size = map.node("size");
    const std::string size_path = map.child("size");
    // Rectangles are flat: [x, y] is what people write; boxes need all three edges.
    if (size.IsSequence() && size.size() == 2 && object.shape == ShapeKind::rectangle) {
      object.size = glm::dvec3(map.parse_number(size[0], size_path + "[0]"),
                               map.parse_number(size[1], size_path + "[1]"), 0.0);
    } else {
      object.size = map.parse_vec3(size, size_path);
    }
    if (object.shape == ShapeKind::plane || object.shape == ShapeKind::sphere)
      fail(context.source, size_path,
           std::string("a ") +
               (object.shape == ShapeKind::plane ? "plane is infinite" : "sphere takes radius") +
               ": size does not apply");
  } else if (object.shape == ShapeKind::rectangle || object.shape == ShapeKind::box) {
    map.required("size");
  }
  if (map.has("radius")) {
    if (object.shape != ShapeKind::sphere)
      fail(context.source, map.child("radius"), "radius applies to spheres only");
    object.radius = map.number("radius", object.radius);
  } else if (object.shape == ShapeKind::sphere) {
    map.required("radius");
  }
  if (map.has("motion"))
    object.motion = parse_motion(context, map.node("motion"), map.child("motion"));
  return object;
}

TransientCubeSpec parse_cube(const Context& context, const YAML::Node& node,
                             const std::string& path, const std::vector<std::string>& cameras) {
  const MapReader map(context, node, path,
                      {"path", "format", "bin_width_m", "start_m", "scale", "camera"});
  TransientCubeSpec cube;
  const std::string file = map.scalar(map.required("path"), map.child("path"));
  if (file.empty()) fail(context.source, map.child("path"), "empty path");
  const fs::path file_path(file);
  cube.path = (file_path.is_absolute() ? file_path : context.base_directory / file_path)
                  .lexically_normal()
                  .string();
  std::string extension = file_path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::optional<CubeFormat> from_extension;
  if (extension == ".npy") from_extension = CubeFormat::npy;
  if (extension == ".exr") from_extension = CubeFormat::exr;
  if (map.has("format")) {
    cube.format =
        map.choice("format", CubeFormat::npy, {{"npy", CubeFormat::npy}, {"exr", CubeFormat::exr}});
    if (from_extension && *from_extension != cube.format)
      fail(context.source, map.child("format"), "contradicts the file extension " + extension,
           quote_value(map.text("format", "")));
  } else if (from_extension) {
    cube.format = *from_extension;
  } else {
    fail(context.source, map.child("path"),
         "cannot tell the format from the extension (use .npy or .exr, or give format)",
         quote_value(file));
  }
  cube.bin_width_m = map.number("bin_width_m", cube.bin_width_m);
  cube.start_m = map.number("start_m", cube.start_m);
  cube.scale = map.number("scale", cube.scale);
  cube.camera = map.has("camera")
                    ? static_cast<std::uint32_t>(resolve(context, map.child("camera"), "camera",
                                                         map.text("camera", ""), cameras))
                    : 0u;
  return cube;
}

Scene parse_document(const Context& context, const YAML::Node& root) {
  if (!root || root.IsNull()) fail(context.source, "", "empty scene file");
  const MapReader map(context, root, "",
                      {"name", "description", "duration_s", "cameras", "lights", "materials",
                       "objects", "medium", "transient_cube", "synthetic_returns", "render"});
  Scene scene;
  scene.source_path = context.source;
  scene.name = map.text("name", fs::path(context.source).stem().string());
  scene.description = map.text("description", "");
  scene.duration_s = map.number("duration_s", 0.0);
  if (!map.has("cameras")) map.required("cameras");
  for_each_item(context, map.node("cameras"), "cameras",
                [&](const YAML::Node& n, const std::string& p, std::size_t i) {
                  scene.cameras.push_back(parse_camera(context, n, p, i));
                });
  const std::vector<std::string> cameras = names_of(scene.cameras);
  for_each_item(context, map.node("lights"), "lights",
                [&](const YAML::Node& n, const std::string& p, std::size_t i) {
                  scene.lights.push_back(parse_light(context, n, p, i, cameras));
                });
  for_each_item(context, map.node("materials"), "materials",
                [&](const YAML::Node& n, const std::string& p, std::size_t) {
                  scene.materials.push_back(parse_material(context, n, p));
                });
  const std::vector<std::string> materials = names_of(scene.materials);
  for_each_item(context, map.node("objects"), "objects",
                [&](const YAML::Node& n, const std::string& p, std::size_t i) {
                  scene.objects.push_back(parse_object(context, n, p, i, materials));
                });
  if (map.has("medium")) {
    const MapReader medium(context, map.node("medium"), "medium",
                           {"scattering_per_m", "absorption_per_m", "anisotropy"});
    MediumSpec spec;
    spec.scattering_per_m = medium.number("scattering_per_m", spec.scattering_per_m);
    spec.absorption_per_m = medium.number("absorption_per_m", spec.absorption_per_m);
    spec.anisotropy = medium.number("anisotropy", spec.anisotropy);
    scene.medium = spec;
  }
  if (map.has("transient_cube"))
    scene.transient_cube =
        parse_cube(context, map.node("transient_cube"), "transient_cube", cameras);
  for_each_item(
      context, map.node("synthetic_returns"), "synthetic_returns",
      [&](const YAML::Node& n, const std::string& p, std::size_t) {
        const MapReader r(context, n, p, {"path_length_m", "weight", "sigma_m", "decay_m"});
        SyntheticReturnSpec spec;
        spec.path_length_m = r.number("path_length_m", spec.path_length_m);
        if (!r.has("path_length_m")) r.required("path_length_m");
        spec.weight = r.number("weight", spec.weight);
        spec.sigma_m = r.number("sigma_m", spec.sigma_m);
        spec.decay_m = r.number("decay_m", spec.decay_m);
        scene.synthetic_returns.push_back(spec);
      });
  if (map.has("render")) {
    const MapReader render(
        context, map.node("render"), "render",
        {"max_bounces", "indirect_noise_target", "max_samples", "bin_width_m", "seed"});
    RenderSpec& r = scene.render;
    r.max_bounces = render.count("max_bounces", r.max_bounces);
    r.indirect_noise_target = render.number("indirect_noise_target", r.indirect_noise_target);
    r.max_samples = render.count("max_samples", r.max_samples);
    r.bin_width_m = render.number("bin_width_m", r.bin_width_m);
    r.seed = static_cast<std::uint64_t>(render.integer("seed", static_cast<std::int64_t>(r.seed), 0,
                                                       std::numeric_limits<std::int64_t>::max()));
  }
  return scene;
}

// ---------------------------------------------------------------------------------------------
// Validation of the data model (also for scenes built in code).

class Checker {
 public:
  explicit Checker(const Scene& scene)
      : source_(scene.source_path.empty() ? std::string("<scene>") : scene.source_path) {}

  [[noreturn]] void error(const std::string& path, const std::string& problem,
                          const std::string& value = {}) const {
    fail(source_, path, problem, value);
  }
  void finite(const std::string& path, double v) const {
    if (!std::isfinite(v)) error(path, "must be a finite number", format_number(v));
  }
  void positive(const std::string& path, double v) const {
    finite(path, v);
    if (!(v > 0)) error(path, "must be > 0", format_number(v));
  }
  void non_negative(const std::string& path, double v) const {
    finite(path, v);
    if (!(v >= 0)) error(path, "must be >= 0", format_number(v));
  }
  void in_closed(const std::string& path, double v, double low, double high) const {
    finite(path, v);
    if (!(v >= low && v <= high))
      error(path, "must be in [" + format_number(low) + ", " + format_number(high) + "]",
            format_number(v));
  }
  void in_open(const std::string& path, double v, double low, double high) const {
    finite(path, v);
    if (!(v > low && v < high))
      error(path, "must be in (" + format_number(low) + ", " + format_number(high) + ")",
            format_number(v));
  }
  void count_in(const std::string& path, std::uint64_t v, std::uint64_t low,
                std::uint64_t high) const {
    if (v < low || v > high)
      error(path, "must be in " + std::to_string(low) + ".." + std::to_string(high),
            std::to_string(v));
  }
  void vec(const std::string& path, const glm::dvec3& v) const {
    for (int i = 0; i < 3; ++i) finite(path + "[" + std::to_string(i) + "]", v[i]);
  }
  void pose(const std::string& path, const Pose& pose) const {
    vec(path + ".position", pose.position);
    const double norm = glm::length(pose.orientation);
    if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-3)
      error(path + ".orientation_xyzw", "not a unit quaternion", format_number(norm));
  }
  void motion(const std::string& path, const Motion& motion) const {
    vec(path + ".velocity_mps", motion.velocity_mps);
    vec(path + ".angular_velocity_radps", motion.angular_velocity_radps);
    vec(path + ".pivot", motion.pivot);
    // Beyond Mach 3 a "motion" is a typo (mm/s or rad/s mix-ups), not a scene.
    if (glm::length(motion.velocity_mps) > 1000.0)
      error(path + ".velocity_mps", "speed above 1000 m/s",
            format_number(glm::length(motion.velocity_mps)));
  }

 private:
  std::string source_;
};

std::uint32_t zeroth_quads(ZerothMoment zeroth) {
  switch (zeroth) {
    case ZerothMoment::low_frequency:
      return Limits::BUCKETS_PER_FREQUENCY;
    case ZerothMoment::unmodulated:
      return 2;
    case ZerothMoment::estimated:
      return 0;
  }
  return 0;
}

void check_waveform(const Checker& check, const std::string& path, const WaveformSpec& w) {
  if (static_cast<unsigned>(w.shape) > static_cast<unsigned>(WaveformShape::triangle))
    check.error(path + ".shape", "unknown waveform shape", std::to_string(unsigned(w.shape)));
  // effective_correlation() returns harmonics 0..31.
  check.count_in(path + ".harmonics", w.harmonics, 1, 31);
  check.in_open(path + ".duty_cycle", w.duty_cycle, 0.0, 1.0);
}

void check_camera(const Checker& check, const std::string& path, const CameraSpec& camera) {
  if (camera.name.empty()) check.error(path + ".name", "empty camera name");
  check.count_in(path + ".sensor_id", camera.sensor_id, 0, Limits::MAX_DEVICES - 1);
  check.count_in(path + ".width", camera.width, 1, Limits::MAX_WIDTH);
  check.count_in(path + ".height", camera.height, 1, Limits::MAX_HEIGHT);
  const Intrinsics& in = camera.intrinsics;
  check.non_negative(path + ".intrinsics.fx", in.fx);
  check.non_negative(path + ".intrinsics.fy", in.fy);
  check.non_negative(path + ".intrinsics.cx", in.cx);
  check.non_negative(path + ".intrinsics.cy", in.cy);
  check.in_open(path + ".intrinsics.fov_deg", in.fov_deg, 0.0, 180.0);
  check.pose(path + ".pose", camera.pose);
  check.motion(path + ".motion", camera.motion);

  const ModulationLimits& lim = camera.limits;
  check.positive(path + ".limits.light_min_hz", lim.light_min_hz);
  check.positive(path + ".limits.light_max_hz", lim.light_max_hz);
  check.positive(path + ".limits.sensor_max_hz", lim.sensor_max_hz);
  if (lim.light_min_hz > lim.light_max_hz)
    check.error(path + ".limits.light_min_hz",
                "above light_max_hz " + format_number(lim.light_max_hz),
                format_number(lim.light_min_hz));

  const SensorSpec& s = camera.sensor;
  const std::string sp = path + ".sensor";
  check_waveform(check, sp + ".light_waveform", s.light_waveform);
  check_waveform(check, sp + ".sensor_waveform", s.sensor_waveform);
  check.positive(sp + ".electrons_per_unit_per_s", s.electrons_per_unit_per_s);
  check.non_negative(sp + ".ambient_electrons_per_s", s.ambient_electrons_per_s);
  check.positive(sp + ".full_well_electrons", s.full_well_electrons);
  check.positive(sp + ".conversion_gain_e_per_dn", s.conversion_gain_e_per_dn);
  check.non_negative(sp + ".read_noise_electrons", s.read_noise_electrons);
  check.count_in(sp + ".adc_bits", s.adc_bits, 1, 16);
  check.non_negative(sp + ".black_level_dn", s.black_level_dn);
  const double adc_max = std::ldexp(1.0, static_cast<int>(s.adc_bits)) - 1.0;
  if (s.black_level_dn >= adc_max)
    check.error(sp + ".black_level_dn",
                "must be below the ADC maximum " + format_number(adc_max) + " DN",
                format_number(s.black_level_dn));
  check.non_negative(sp + ".fpn_phase_rad", s.fpn_phase_rad);
  check.non_negative(sp + ".fpn_amplitude", s.fpn_amplitude);
  check.non_negative(sp + ".fpn_correlation_px", s.fpn_correlation_px);
  check.finite(sp + ".thermal_drift_rad_per_s", s.thermal_drift_rad_per_s);
  check.positive(sp + ".thermal_drift_tau_s", s.thermal_drift_tau_s);
  check.in_closed(sp + ".outlier_probability", s.outlier_probability, 0.0, 1.0);
  // Crystal oscillators are within ±100 ppm; 1000 ppm means a unit mistake.
  check.in_closed(sp + ".clock_offset_ppm", s.clock_offset_ppm, -1000.0, 1000.0);

  const CaptureSpec& c = camera.capture;
  const std::string cp = path + ".capture";
  check.count_in(cp + ".order", c.order, 1, Limits::MAX_ORDER);
  check.positive(cp + ".base_frequency_hz", c.base_frequency_hz);
  check.positive(cp + ".exposure_s", c.exposure_s);
  check.positive(cp + ".frame_rate_hz", c.frame_rate_hz);
  if (static_cast<unsigned>(c.phase_scheme) > static_cast<unsigned>(PhaseScheme::arccos))
    check.error(cp + ".phase_scheme", "unknown phase scheme",
                std::to_string(unsigned(c.phase_scheme)));
  if (static_cast<unsigned>(c.zeroth_moment) > static_cast<unsigned>(ZerothMoment::estimated))
    check.error(cp + ".zeroth_moment", "unknown zeroth moment mode",
                std::to_string(unsigned(c.zeroth_moment)));
  check.count_in(cp + ".phase_steps", c.phase_steps, 1, 64);
  check.count_in(cp + ".takes", c.takes, 1, 10000);
  // Harmonic j is modulated at j·f on light and sensor (seed 002 Sec. 3: light 12–80 MHz,
  // sensor ≤ 95 MHz).
  if (c.base_frequency_hz < lim.light_min_hz)
    check.error(cp + ".base_frequency_hz",
                "below the light's lowest modulation frequency limits.light_min_hz = " +
                    format_number(lim.light_min_hz) + " Hz",
                format_number(c.base_frequency_hz));
  const double top = c.base_frequency_hz * c.order;
  if (top > lim.light_max_hz)
    check.error(cp + ".base_frequency_hz",
                "base_frequency_hz x order = " + format_number(top) +
                    " Hz is above limits.light_max_hz = " + format_number(lim.light_max_hz) + " Hz",
                format_number(c.base_frequency_hz));
  if (top > lim.sensor_max_hz)
    check.error(cp + ".base_frequency_hz",
                "base_frequency_hz x order = " + format_number(top) +
                    " Hz is above limits.sensor_max_hz = " + format_number(lim.sensor_max_hz) +
                    " Hz",
                format_number(c.base_frequency_hz));
  if (c.zeroth_moment == ZerothMoment::low_frequency) {
    // The b_0 quads are exempt from light_min_hz (seed 000 Sec. 6 uses 900 kHz), but they must
    // stay well below the first harmonic to approximate a DC measurement.
    check.positive(cp + ".zeroth_frequency_hz", c.zeroth_frequency_hz);
    if (c.zeroth_frequency_hz >= c.base_frequency_hz)
      check.error(cp + ".zeroth_frequency_hz",
                  "must be below base_frequency_hz = " + format_number(c.base_frequency_hz) + " Hz",
                  format_number(c.zeroth_frequency_hz));
  }
  const std::uint32_t quads = zeroth_quads(c.zeroth_moment) +
                              Limits::BUCKETS_PER_FREQUENCY * c.order +
                              (c.heterodyne_cycles != 0 ? Limits::BUCKETS_PER_FREQUENCY : 0);
  if (quads > Limits::MAX_QUADS)
    check.error(
        cp + ".order",
        "needs " + std::to_string(quads) + " quads per frame, more than Limits.MAX_QUADS = " +
            std::to_string(Limits::MAX_QUADS) + " (4 per harmonic + b_0 quads + 4 heterodyne)",
        std::to_string(c.order));
  if (c.heterodyne_cycles != 0) {
    // Sensor runs at f + k/T (seed 002 Eq. 6).
    const double sensor_hz = c.base_frequency_hz + c.heterodyne_cycles / c.exposure_s;
    if (!(sensor_hz > 0) || sensor_hz > lim.sensor_max_hz)
      check.error(cp + ".heterodyne_cycles",
                  "sensor frequency f + k/T = " + format_number(sensor_hz) +
                      " Hz is outside (0, limits.sensor_max_hz]",
                  std::to_string(c.heterodyne_cycles));
  }
  const double exposure_time = quads * c.exposure_s;
  if (exposure_time > 1.0 / c.frame_rate_hz)
    check.error(cp + ".frame_rate_hz",
                std::to_string(quads) + " quads x exposure_s = " + format_number(exposure_time) +
                    " s do not fit in one frame period 1/frame_rate_hz",
                format_number(c.frame_rate_hz));
}

/// The shape in a NumPy .npy header (format 1.0–3.0), or an empty vector with `problem` set.
/// Only the header is read: the cube itself is transient_cube.hpp's business.
std::vector<std::int64_t> npy_shape(const std::string& path, std::string& problem) {
  std::ifstream file(path, std::ios::binary);
  char preamble[12] = {};
  if (!file.read(preamble, 10) || std::string_view(preamble, 6) != "\x93NUMPY") {
    problem = "not a NumPy .npy file (bad magic)";
    return {};
  }
  std::size_t header_length = 0;
  const auto byte = [&](int i) {
    return static_cast<std::size_t>(static_cast<unsigned char>(preamble[i]));
  };
  if (preamble[6] == 1) {
    header_length = byte(8) | byte(9) << 8;
  } else if (preamble[6] == 2 || preamble[6] == 3) {
    if (!file.read(preamble + 10, 2))
      return problem = "truncated .npy header", std::vector<std::int64_t>{};
    header_length = byte(8) | byte(9) << 8 | byte(10) << 16 | byte(11) << 24;
  } else {
    problem = "unsupported .npy version " + std::to_string(int(preamble[6]));
    return {};
  }
  if (header_length > 65536)
    return problem = "implausible .npy header length", std::vector<std::int64_t>{};
  std::string header(header_length, '\0');
  if (!file.read(header.data(), static_cast<std::streamsize>(header_length)))
    return problem = "truncated .npy header", std::vector<std::int64_t>{};
  const auto key = header.find("'shape'");
  const auto open = header.find('(', key == std::string::npos ? 0 : key);
  const auto close = header.find(')', open == std::string::npos ? 0 : open);
  if (key == std::string::npos || open == std::string::npos || close == std::string::npos)
    return problem = "no shape in the .npy header", std::vector<std::int64_t>{};
  std::vector<std::int64_t> shape;
  std::string_view dims(header.data() + open + 1, close - open - 1);
  while (!dims.empty()) {
    while (!dims.empty() && (dims.front() == ' ' || dims.front() == ',')) dims.remove_prefix(1);
    if (dims.empty()) break;
    std::int64_t value = 0;
    const auto [end, error] = std::from_chars(dims.data(), dims.data() + dims.size(), value);
    if (error != std::errc{})
      return problem = "bad shape in the .npy header", std::vector<std::int64_t>{};
    shape.push_back(value);
    dims.remove_prefix(static_cast<std::size_t>(end - dims.data()));
  }
  return shape;
}

/// yaml-cpp's marks count from 0; editors count lines and columns from 1.
std::string position(const YAML::Mark& mark) {
  if (mark.is_null()) return "";
  return "line " + std::to_string(mark.line + 1) + ", column " + std::to_string(mark.column + 1);
}

}  // namespace

// -------------------------------------------------------------------------------------------------

void validate_scene(const Scene& scene) {
  const Checker check(scene);
  if (scene.cameras.empty()) check.error("cameras", "a scene needs at least one camera");
  check.count_in("cameras", scene.cameras.size(), 1, Limits::MAX_DEVICES);
  check.non_negative("duration_s", scene.duration_s);
  std::set<std::string> camera_names;
  std::set<std::uint32_t> sensor_ids;
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) {
    const std::string path = "cameras[" + std::to_string(i) + "]";
    check_camera(check, path, scene.cameras[i]);
    if (!camera_names.insert(scene.cameras[i].name).second)
      check.error(path + ".name", "duplicate camera name", quote_value(scene.cameras[i].name));
    if (!sensor_ids.insert(scene.cameras[i].sensor_id).second)
      check.error(path + ".sensor_id", "duplicate sensor_id",
                  std::to_string(scene.cameras[i].sensor_id));
  }

  if (scene.lights.empty())
    check.error("lights", "a scene needs at least one light (synthetic returns use light 0)");
  check.count_in("lights", scene.lights.size(), 1, kMaxLights);
  for (std::size_t i = 0; i < scene.lights.size(); ++i) {
    const LightSpec& light = scene.lights[i];
    const std::string path = "lights[" + std::to_string(i) + "]";
    if (light.device < -1 || light.device >= static_cast<std::int32_t>(scene.cameras.size()))
      check.error(
          path + ".device",
          "names no camera (" + std::to_string(scene.cameras.size()) + " cameras; -1 = none)",
          std::to_string(light.device));
    if (light.colocated && light.device < 0)
      check.error(path + ".colocated", "an unmodulated lamp has no camera to sit at");
    check.pose(path + ".pose", light.pose);
    check.positive(path + ".power", light.power);
    check.in_closed(path + ".beam_half_angle_deg", light.beam_half_angle_deg, 1e-6, 180.0);
  }

  std::set<std::string> light_names;
  for (std::size_t i = 0; i < scene.lights.size(); ++i)
    if (!scene.lights[i].name.empty() && !light_names.insert(scene.lights[i].name).second)
      check.error("lights[" + std::to_string(i) + "].name", "duplicate light name",
                  quote_value(scene.lights[i].name));
  std::set<std::string> object_names;
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    if (!scene.objects[i].name.empty() && !object_names.insert(scene.objects[i].name).second)
      check.error("objects[" + std::to_string(i) + "].name", "duplicate object name",
                  quote_value(scene.objects[i].name));

  std::set<std::string> material_names;
  for (std::size_t i = 0; i < scene.materials.size(); ++i) {
    const MaterialSpec& m = scene.materials[i];
    const std::string path = "materials[" + std::to_string(i) + "]";
    if (m.name.empty()) check.error(path + ".name", "empty material name");
    if (!material_names.insert(m.name).second)
      check.error(path + ".name", "duplicate material name", quote_value(m.name));
    if (static_cast<unsigned>(m.kind) > static_cast<unsigned>(MaterialKind::mirror))
      check.error(path + ".kind", "unknown material kind", std::to_string(unsigned(m.kind)));
    check.in_closed(path + ".albedo", m.albedo, 0.0, 1.0);
    check.in_closed(path + ".reflectance", m.reflectance, 0.0, 1.0);
    check.non_negative(path + ".roughness_rad", m.roughness_rad);
    if (m.subsurface) {
      if (m.kind != MaterialKind::lambertian)
        check.error(path + ".subsurface", "only Lambertian materials have a subsurface response");
      check.non_negative(path + ".subsurface.sigma_m", m.subsurface->sigma_m);
      check.non_negative(path + ".subsurface.decay_m", m.subsurface->decay_m);
    }
  }

  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectSpec& o = scene.objects[i];
    const std::string path = "objects[" + std::to_string(i) + "]";
    if (o.material >= scene.materials.size())
      check.error(path + ".material",
                  "index out of range (" + std::to_string(scene.materials.size()) + " materials)",
                  std::to_string(o.material));
    if (static_cast<unsigned>(o.shape) > static_cast<unsigned>(ShapeKind::sphere))
      check.error(path + ".shape", "unknown shape", std::to_string(unsigned(o.shape)));
    check.pose(path + ".pose", o.pose);
    check.motion(path + ".motion", o.motion);
    if (o.shape == ShapeKind::rectangle) {
      check.positive(path + ".size[0]", o.size.x);
      check.positive(path + ".size[1]", o.size.y);
    } else if (o.shape == ShapeKind::box) {
      check.positive(path + ".size[0]", o.size.x);
      check.positive(path + ".size[1]", o.size.y);
      check.positive(path + ".size[2]", o.size.z);
    } else if (o.shape == ShapeKind::sphere) {
      check.positive(path + ".radius", o.radius);
    }
  }

  if (scene.medium) {
    check.non_negative("medium.scattering_per_m", scene.medium->scattering_per_m);
    check.non_negative("medium.absorption_per_m", scene.medium->absorption_per_m);
    check.in_open("medium.anisotropy", scene.medium->anisotropy, -1.0, 1.0);
  }

  if (scene.transient_cube) {
    const TransientCubeSpec& cube = *scene.transient_cube;
    if (cube.path.empty()) check.error("transient_cube.path", "empty path");
    std::error_code error;
    if (!fs::is_regular_file(cube.path, error))
      check.error("transient_cube.path", "file not found", quote_value(cube.path));
    if (static_cast<unsigned>(cube.format) > static_cast<unsigned>(CubeFormat::exr))
      check.error("transient_cube.format", "unknown format", std::to_string(unsigned(cube.format)));
    if (cube.format == CubeFormat::npy && cube.camera < scene.cameras.size()) {
      // The cube replaces this camera's pixels one to one: (H, W, T) = (height, width, bins).
      std::string problem;
      const std::vector<std::int64_t> shape = npy_shape(cube.path, problem);
      if (!problem.empty()) check.error("transient_cube.path", problem, quote_value(cube.path));
      const CameraSpec& camera = scene.cameras[cube.camera];
      std::string listed;
      for (auto d : shape) listed += (listed.empty() ? "" : ", ") + std::to_string(d);
      if (shape.size() != 3 || shape[0] != camera.height || shape[1] != camera.width ||
          shape[2] < 1)
        check.error("transient_cube.path",
                    "cube shape (" + listed + ") does not fit camera " + quote_value(camera.name) +
                        ": expected (height " + std::to_string(camera.height) + ", width " +
                        std::to_string(camera.width) + ", bins)",
                    quote_value(cube.path));
    }
    check.positive("transient_cube.bin_width_m", cube.bin_width_m);
    check.non_negative("transient_cube.start_m", cube.start_m);
    check.positive("transient_cube.scale", cube.scale);
    if (cube.camera >= scene.cameras.size())
      check.error("transient_cube.camera", "names no camera", std::to_string(cube.camera));
  }

  check.count_in("synthetic_returns", scene.synthetic_returns.size(), 0, 64);
  for (std::size_t i = 0; i < scene.synthetic_returns.size(); ++i) {
    const SyntheticReturnSpec& r = scene.synthetic_returns[i];
    const std::string path = "synthetic_returns[" + std::to_string(i) + "]";
    check.non_negative(path + ".path_length_m", r.path_length_m);
    check.positive(path + ".weight", r.weight);
    check.non_negative(path + ".sigma_m", r.sigma_m);
    check.non_negative(path + ".decay_m", r.decay_m);
  }

  if (!scene.synthetic_returns.empty() && !scene.lights.empty() && scene.lights[0].device != 0)
    check.error("lights[0].device",
                "synthetic_returns are lit by light 0, which camera 0 must modulate",
                std::to_string(scene.lights[0].device));

  if (scene.objects.empty() && scene.synthetic_returns.empty() && !scene.transient_cube)
    check.error("objects",
                "the scene has nothing to see: give objects, synthetic_returns or a "
                "transient_cube");

  const RenderSpec& r = scene.render;
  check.count_in("render.max_bounces", r.max_bounces, 0, 8);
  check.in_open("render.indirect_noise_target", r.indirect_noise_target, 0.0, 1.0);
  check.count_in("render.max_samples", r.max_samples, 1, 1u << 20);
  check.positive("render.bin_width_m", r.bin_width_m);
}

Scene parse_scene(const std::string& yaml_text, const std::string& source_name,
                  const std::string& base_directory) {
  const Context context{source_name, fs::path(base_directory.empty() ? "." : base_directory)};
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    // Keep yaml-cpp's position (0-based in the mark; editors count from 1).
    fail(source_name, position(e.mark), "YAML syntax error: " + e.msg);
  }
  Scene scene;
  try {
    scene = parse_document(context, root);
  } catch (const SceneError&) {
    throw;
  } catch (const YAML::Exception& e) {
    // Anything yaml-cpp itself rejects while we walk the tree (aliases to odd nodes etc.).
    fail(source_name, position(e.mark), "malformed YAML: " + e.msg);
  }
  validate_scene(scene);
  return scene;
}

Scene load_scene(const std::string& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) fail(path, "", "scene file not found");
  std::ifstream file(path, std::ios::binary);
  if (!file) fail(path, "", "cannot open scene file");
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) fail(path, "", "read error");
  const fs::path parent = fs::path(path).parent_path();
  return parse_scene(text.str(), path, parent.empty() ? std::string(".") : parent.string());
}

}  // namespace tofpipe::sim
