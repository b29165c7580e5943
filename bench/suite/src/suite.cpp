#include "tofpipe/bench/suite.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <set>

#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/sim/yaml_value_text.hpp"

namespace tofpipe::bench {
namespace fs = std::filesystem;

const char* to_string(SceneKind kind) noexcept {
  switch (kind) {
    case SceneKind::sparse:
      return "sparse";
    case SceneKind::diffuse:
      return "diffuse";
    case SceneKind::mixed:
      return "mixed";
  }
  return "mixed";
}

const SuiteScene& Suite::scene(const std::string& name) const {
  for (const auto& s : scenes)
    if (s.name == name) return s;
  throw std::out_of_range("suite " + this->name + ": no scene '" + name + "'");
}

std::vector<double> Suite::base_frequencies(const SuiteRun& run, std::uint32_t m) const {
  if (!run.base_frequency_hz.empty()) return run.base_frequency_hz;
  const auto it = frequencies.find(m);
  return it == frequencies.end() ? std::vector<double>{} : it->second;
}

namespace {

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

// Reads one mapping whose keys must all be known; every failure names file, field and value.
class Reader {
 public:
  Reader(std::string file, YAML::Node node, std::string path, std::vector<std::string> known)
      : file_(std::move(file)), node_(std::move(node)), path_(std::move(path)) {
    if (!node_.IsMap()) fail(path_.empty() ? "(top level)" : path_, "expected a mapping", node_);
    for (const auto& entry : node_) {
      const std::string key = entry.first.Scalar();
      if (std::find(known.begin(), known.end(), key) == known.end())
        fail(child(key), "unknown key (known: " + join(known) + ")", entry.first);
    }
  }

  [[noreturn]] void fail(const std::string& field, const std::string& problem,
                         const YAML::Node& value) const {
    throw SuiteError(file_ + ": " + field + ": " + problem +
                     " (value: " + sim::describe_yaml_value(value) + ")");
  }
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw SuiteError(file_ + ": " + field + ": " + problem);
  }

  std::string child(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  bool has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node node(const std::string& key) const { return node_[key]; }
  const std::string& file() const { return file_; }

  YAML::Node required(const std::string& key) const {
    if (!has(key)) fail(child(key), "missing (required)");
    return node_[key];
  }

  double to_number(const YAML::Node& v, const std::string& field) const {
    if (!v.IsScalar()) fail(field, "expected a number", v);
    const std::string& text = v.Scalar();
    std::string_view digits = text;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
    double x = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), x);
    if (digits.empty() || error != std::errc{} || end != digits.data() + digits.size() ||
        !std::isfinite(x))
      fail(field, "expected a finite number", v);
    return x;
  }
  double number(const std::string& key, double fallback, double low, double high) const {
    if (!has(key)) return fallback;
    const double x = to_number(node_[key], child(key));
    if (x < low || x > high)
      fail(child(key), "must lie in [" + fmt(low) + ", " + fmt(high) + "]", node_[key]);
    return x;
  }
  std::uint32_t to_count(const YAML::Node& v, const std::string& field, std::uint32_t low,
                         std::uint32_t high) const {
    const double x = to_number(v, field);
    if (x != std::floor(x) || x < low || x > high)
      fail(field, "expected an integer in " + std::to_string(low) + ".." + std::to_string(high), v);
    return std::uint32_t(x);
  }
  std::uint32_t count(const std::string& key, std::uint32_t fallback, std::uint32_t low,
                      std::uint32_t high) const {
    return has(key) ? to_count(node_[key], child(key), low, high) : fallback;
  }
  std::string text(const std::string& key, const std::string& fallback) const {
    if (!has(key)) return fallback;
    if (!node_[key].IsScalar()) fail(child(key), "expected a single value", node_[key]);
    return node_[key].Scalar();
  }
  /// A list (a single scalar counts as a list of one).
  std::vector<YAML::Node> list(const std::string& key) const {
    std::vector<YAML::Node> out;
    const YAML::Node v = node_[key];
    if (!v) return out;
    if (v.IsScalar()) return {v};
    if (!v.IsSequence()) fail(child(key), "expected a list", v);
    for (const auto& item : v) out.push_back(item);
    return out;
  }
  std::vector<double> numbers(const std::string& key, double low, double high) const {
    std::vector<double> out;
    const auto items = list(key);
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::string field = child(key) + "[" + std::to_string(i) + "]";
      const double x = to_number(items[i], field);
      if (x < low || x > high)
        fail(field, "must lie in [" + fmt(low) + ", " + fmt(high) + "]", items[i]);
      out.push_back(x);
    }
    return out;
  }
  std::vector<core::Method> methods(const std::string& key) const {
    std::vector<core::Method> out;
    const auto items = list(key);
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::string field = child(key) + "[" + std::to_string(i) + "]";
      const auto method =
          items[i].IsScalar() ? core::method_from_string(items[i].Scalar()) : std::nullopt;
      if (!method)
        fail(field,
             "unknown method (known: naive, two_frequency, two_dirac, mese, pisarenko, adaptive)",
             items[i]);
      out.push_back(*method);
    }
    return out;
  }
  std::vector<std::uint32_t> orders(const std::string& key) const {
    std::vector<std::uint32_t> out;
    const auto items = list(key);
    for (std::size_t i = 0; i < items.size(); ++i)
      out.push_back(to_count(items[i], child(key) + "[" + std::to_string(i) + "]", 1,
                             msgs::Limits::MAX_ORDER));
    return out;
  }

  static std::string fmt(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", x);
    return text;
  }

 private:
  std::string file_;
  YAML::Node node_;
  std::string path_;
};

bool plain_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

std::string resolve(const std::string& path, const std::string& source_dir) {
  const fs::path p(path);
  return p.is_absolute() ? p.string() : (fs::path(source_dir) / p).lexically_normal().string();
}

}  // namespace

Suite load_suite(const std::string& path, const std::string& source_dir) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw SuiteError(path + ": cannot open the suite file");
  } catch (const YAML::Exception& e) {
    throw SuiteError(path + ": not valid YAML: " + e.what());
  }
  const Reader top(
      path, root, "",
      {"name", "description", "calibration_takes", "speed_min_seconds", "cdf_pixels",
       "multipath_ratio", "frequencies", "limits", "scenes", "runs", "maps", "stability"});
  Suite suite;
  suite.source_path = path;
  suite.name = top.text("name", fs::path(path).stem().string());
  if (!plain_name(suite.name)) top.fail("name", "use [a-z0-9_] only", top.node("name"));
  suite.calibration_takes = top.count("calibration_takes", 20, 2, 1000);
  suite.speed_min_seconds = top.number("speed_min_seconds", 0.2, 0.0, 60.0);
  suite.cdf_pixels = top.count("cdf_pixels", 1000, 0, 1u << 20);
  suite.multipath_ratio = top.number("multipath_ratio", 0.05, 0.0, 10.0);

  // frequencies: [{m: [2, 3], hz: [23e6]}, ...]
  const auto frequency_items = top.list("frequencies");
  for (std::size_t i = 0; i < frequency_items.size(); ++i) {
    const Reader r(path, frequency_items[i], "frequencies[" + std::to_string(i) + "]", {"m", "hz"});
    r.required("m");
    r.required("hz");
    const auto hz = r.numbers("hz", 1e5, 1e9);
    for (std::uint32_t m : r.orders("m")) suite.frequencies[m] = hz;
  }

  if (top.has("limits")) {
    const Reader r(path, top.node("limits"), "limits",
                   {"light_min_hz", "light_max_hz", "sensor_max_hz"});
    suite.limits.enabled = true;
    suite.limits.light_min_hz = r.number("light_min_hz", 12e6, 0.0, 1e9);
    suite.limits.light_max_hz = r.number("light_max_hz", 80e6, 1e5, 1e9);
    suite.limits.sensor_max_hz = r.number("sensor_max_hz", 95e6, 1e5, 1e9);
    if (suite.limits.light_min_hz >= suite.limits.light_max_hz)
      r.fail("limits.light_min_hz", "must be below light_max_hz", r.node("light_min_hz"));
  }

  const auto scene_items = top.list("scenes");
  std::set<std::string> names;
  for (std::size_t i = 0; i < scene_items.size(); ++i) {
    const std::string field = "scenes[" + std::to_string(i) + "]";
    const Reader r(path, scene_items[i], field,
                   {"name", "path", "kind", "width", "height", "takes", "frames", "max_samples"});
    SuiteScene s;
    s.name = r.text("name", "");
    if (!plain_name(s.name))
      r.fail(field + ".name", "required, [a-z0-9_] only", r.required("name"));
    if (!names.insert(s.name).second)
      r.fail(field + ".name", "duplicate scene name", r.node("name"));
    s.path = resolve(r.text("path", ""), source_dir);
    if (!r.has("path")) r.fail(field + ".path", "missing (required)");
    if (!fs::exists(s.path)) r.fail(field + ".path", "no such file: " + s.path, r.node("path"));
    const std::string kind = r.text("kind", "");
    if (kind == "sparse")
      s.kind = SceneKind::sparse;
    else if (kind == "diffuse")
      s.kind = SceneKind::diffuse;
    else if (kind == "mixed")
      s.kind = SceneKind::mixed;
    else
      r.fail(field + ".kind", "required: sparse, diffuse or mixed",
             r.has("kind") ? r.node("kind") : YAML::Node());
    s.width = r.count("width", 0, 0, msgs::Limits::MAX_WIDTH);
    s.height = r.count("height", 0, 0, msgs::Limits::MAX_HEIGHT);
    s.takes = r.count("takes", 0, 0, 64);
    s.frames = r.count("frames", 1, 1, 100);
    s.max_samples = r.count("max_samples", 0, 0, 1u << 20);
    suite.scenes.push_back(s);
  }

  const auto run_items = top.list("runs");
  for (std::size_t i = 0; i < run_items.size(); ++i) {
    const std::string field = "runs[" + std::to_string(i) + "]";
    const Reader r(path, run_items[i], field,
                   {"scenes", "methods", "m", "snr", "base_frequency_hz"});
    SuiteRun run;
    const auto scene_names = r.list("scenes");
    for (std::size_t k = 0; k < scene_names.size(); ++k) {
      const std::string name = scene_names[k].IsScalar() ? scene_names[k].Scalar() : "";
      if (!names.count(name))
        r.fail(field + ".scenes[" + std::to_string(k) + "]", "not a scene of `scenes`",
               scene_names[k]);
      run.scenes.push_back(name);
    }
    if (run.scenes.empty()) r.fail(field + ".scenes", "missing or empty (required)");
    run.methods = r.methods("methods");
    if (run.methods.empty()) r.fail(field + ".methods", "missing or empty (required)");
    run.m = r.orders("m");
    if (run.m.empty()) r.fail(field + ".m", "missing or empty (required)");
    const auto snr_items = r.list("snr");
    for (std::size_t k = 0; k < snr_items.size(); ++k) {
      const std::string f = field + ".snr[" + std::to_string(k) + "]";
      if (snr_items[k].IsScalar() && snr_items[k].Scalar() == "scene") {
        run.snr.push_back(std::nullopt);
        continue;
      }
      const double x = r.to_number(snr_items[k], f);
      if (x <= 0 || x > 1e5) r.fail(f, "must be 'scene' or a number in (0, 1e5]", snr_items[k]);
      run.snr.push_back(x);
    }
    if (run.snr.empty()) run.snr.push_back(std::nullopt);
    run.base_frequency_hz = r.numbers("base_frequency_hz", 1e5, 1e9);
    for (std::uint32_t m : run.m)
      if (suite.base_frequencies(run, m).empty())
        r.fail(field + ".m", "no base frequency for m = " + std::to_string(m) +
                                 " (add it to `frequencies` or give base_frequency_hz)");
    suite.runs.push_back(run);
  }
  if (suite.runs.empty() && top.has("runs")) top.fail("runs", "empty list", top.node("runs"));

  const auto map_items = top.list("maps");
  for (std::size_t i = 0; i < map_items.size(); ++i) {
    const std::string field = "maps[" + std::to_string(i) + "]";
    const Reader r(path, map_items[i], field, {"scene", "m"});
    SuiteMap map;
    map.scene = r.text("scene", "");
    if (!names.count(map.scene))
      r.fail(field + ".scene", "not a scene of `scenes`", r.required("scene"));
    map.m = r.to_count(r.required("m"), field + ".m", 1, msgs::Limits::MAX_ORDER);
    suite.maps.push_back(map);
  }

  if (top.has("stability")) {
    const Reader r(path, top.node("stability"), "stability",
                   {"methods", "m", "trials_width", "trials_height", "first_path_m", "first_weight",
                    "separation_m", "snr", "snr_map_strength", "strength", "strength_map_snr",
                    "template_scene"});
    StabilityStudy& st = suite.stability;
    st.enabled = true;
    st.methods = r.methods("methods");
    if (st.methods.empty()) r.fail("stability.methods", "missing or empty (required)");
    st.m = r.orders("m");
    if (st.m.empty()) r.fail("stability.m", "missing or empty (required)");
    for (std::uint32_t m : st.m)
      if (!suite.frequencies.count(m))
        r.fail("stability.m",
               "no base frequency for m = " + std::to_string(m) + " in `frequencies`");
    st.trials_width = r.count("trials_width", 8, 1, 256);
    st.trials_height = r.count("trials_height", 8, 1, 256);
    st.first_path_m = r.number("first_path_m", 3.0, 0.0, 1000.0);
    st.first_weight = r.number("first_weight", 0.3, 1e-6, 1e3);
    st.separation_m = r.numbers("separation_m", 1e-4, 1000.0);
    st.snr = r.numbers("snr", 1e-2, 1e5);
    st.snr_map_strength = r.number("snr_map_strength", 0.5, 1e-3, 10.0);
    st.strength = r.numbers("strength", 1e-3, 10.0);
    st.strength_map_snr = r.number("strength_map_snr", 100, 1e-2, 1e5);
    st.template_scene =
        resolve(r.text("template_scene", "sim/scenes/fig11a_sparse.yaml"), source_dir);
    if (!fs::exists(st.template_scene))
      r.fail("stability.template_scene", "no such file: " + st.template_scene,
             r.node("template_scene"));
    if (st.separation_m.empty()) r.fail("stability.separation_m", "missing or empty (required)");
  }
  if (suite.runs.empty() && !suite.stability.enabled)
    top.fail("runs", "the suite has neither `runs` nor `stability`: nothing to run");
  return suite;
}

}  // namespace tofpipe::bench
