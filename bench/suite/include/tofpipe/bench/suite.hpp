// The bench suite file (issue 6 §1, docs/bench.md "Suite file"): which scenes, methods, orders m,
// base frequencies and SNR levels `tofpipe bench` runs, and the two-return stability study.
// Loaded from YAML; every error names the file, the field (dotted path) and the value, like
// sim/src/scene_loader.cpp.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tofpipe/core/batch.hpp"

namespace tofpipe::bench {

/// A bad suite file: the message names the file, the field and the value.
class SuiteError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The character of a scene (results.csv `kind`).
enum class SceneKind : std::uint8_t { sparse, diffuse, mixed };
const char* to_string(SceneKind kind) noexcept;

struct SuiteScene {
  std::string name;  ///< results.csv `scene` ([a-z0-9_])
  std::string path;  ///< scene YAML, resolved against the repository root (absolute after load)
  SceneKind kind = SceneKind::mixed;
  std::uint32_t width = 0, height = 0;  ///< 0: the scene camera's
  std::uint32_t takes = 0;              ///< takes averaged per output frame; 0: the scene's
  std::uint32_t frames = 1;             ///< output frames evaluated (accuracy)
  std::uint32_t max_samples = 0;        ///< render.max_samples override; 0: the scene's
};

/// One block of the sweep: every listed scene × method × m × base frequency (from
/// `frequencies`) × SNR level.
struct SuiteRun {
  std::vector<std::string> scenes;  ///< names of `scenes` entries
  std::vector<core::Method> methods;
  std::vector<std::uint32_t> m;
  /// Nominal SNR levels |b₁|/σ(b₁); nullopt = the scene's own exposure ("scene").
  std::vector<std::optional<double>> snr;
  /// Per-run override of the base frequencies [Hz] for every m; empty: `frequencies`.
  std::vector<double> base_frequency_hz;
};

/// Where the per-pixel maps (maps/*.npy) are written for.
struct SuiteMap {
  std::string scene;
  std::uint32_t m = 0;
};

/// Two-return stability maps (stability.csv): synthetic two-Dirac pixels through the sensor model.
struct StabilityStudy {
  bool enabled = false;
  std::vector<core::Method> methods;
  std::vector<std::uint32_t> m;
  std::uint32_t trials_width = 8, trials_height = 8;  ///< trials = width × height pixels per cell
  double first_path_m = 3.0;                          ///< optical path of the first return [m]
  double first_weight = 0.3;                          ///< [a.u.]
  std::vector<double> separation_m;                   ///< range separation of the returns [m]
  std::vector<double> snr;                            ///< SNR levels of the separation × SNR map
  double snr_map_strength = 0.5;                      ///< a₂/a₁ of the separation × SNR map
  std::vector<double> strength;   ///< a₂/a₁ of the strength × separation map
  double strength_map_snr = 100;  ///< SNR of the strength × separation map
  std::string template_scene;     ///< scene file whose camera/sensor/light are used (absolute)
};

/// Camera modulation limits applied to every scene of the study (documented override).
struct LimitsOverride {
  bool enabled = false;
  double light_min_hz = 0, light_max_hz = 0, sensor_max_hz = 0;
};

struct Suite {
  std::string name;
  std::string source_path;
  std::uint32_t calibration_takes = 20;
  double speed_min_seconds = 0.2;   ///< each speed measurement repeats process() at least this long
  std::uint32_t cdf_pixels = 1000;  ///< pixels (evenly strided) the cdf_error is averaged over
  double multipath_ratio = 0.05;    ///< truth indirect / direct above this: multipath pixel
  std::map<std::uint32_t, std::vector<double>> frequencies;  ///< m → base frequencies [Hz]
  LimitsOverride limits;
  std::vector<SuiteScene> scenes;
  std::vector<SuiteRun> runs;
  std::vector<SuiteMap> maps;
  StabilityStudy stability;

  const SuiteScene& scene(const std::string& name) const;  ///< throws std::out_of_range
  /// Base frequencies of `run` at order m (the run's own, else `frequencies[m]`).
  std::vector<double> base_frequencies(const SuiteRun& run, std::uint32_t m) const;
};

/// Loads and validates a suite file. Relative scene paths are resolved against `source_dir`
/// (the repository root). Throws SuiteError.
Suite load_suite(const std::string& path, const std::string& source_dir);

}  // namespace tofpipe::bench
