// The physical sensor model (sensor_model.hpp; equations and conventions in
// docs/sim-sensor-model.md).
//
// Precompute splits every quad's expected electrons into
//   e_q(p) = dc_q(p) + Σ_c Re(κ_c · X_c(p))
// with per-quad complex coefficients κ_c (exposure, gain, DDS amplitude, waveform coefficients,
// sensor phase ψ, light phase) and per-pixel phasor fields X_c (fixed-pattern gain and delay,
// the transient's characteristic function, the finite-exposure / phase-scheme factor). Fields are
// shared between quads that differ only in ψ or light phase (the four buckets of one frequency).
// expose() then rotates κ_c by the drift / glitch delay and the beat phase of free-running
// light sources, and only re-sums when a rotation is not the identity; otherwise it reads the
// double-precision mean directly (static homodyne scenes: one load per pixel·quad).
#include "tofpipe/sim/sensor_model.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "noise.hpp"
#include "sensor_sample.hpp"
#include "tofpipe/core/conventions.hpp"
#include "tofpipe/msgs/limits.hpp"
#include "waveform.hpp"

namespace tofpipe::sim {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
/// A component is kept if |S_hS·L_hL|·(scheme or beat attenuation) exceeds this share of the
/// largest diagonal |c_h| of the same light (docs: "negligible harmonics").
constexpr double kNegligibleComponent = 1e-4;
constexpr std::size_t kMaxQuads = 256;             // stack arrays of expose()
constexpr std::size_t kMaxComponentsTotal = 4096;  // stack arrays of expose()
constexpr double kMaxWeight = 1e12;                ///< largest |weight| of a return or bin [a.u.]
// Stream tags of the random keys (so FPN, glitches and noise never share a sequence).
constexpr std::uint64_t kStreamGain = 1, kStreamDelay = 2, kStreamGlitch = 3, kStreamNoise = 4;
/// Device key of a camera without fpn_seed: this constant xor its sensor_id (a nonzero constant
/// so that sensor_id 0 does not collide with fpn_seed values near 0).
constexpr std::uint64_t kDeviceKeyFromSensorId = 0x9e3779b97f4a7c15ull;
// Synchronisation glitch: phase slip magnitude at the base frequency [rad].
constexpr double kGlitchMinRad = 0.3, kGlitchMaxRad = 3.0;

template <class T>
std::string to_text(const T& value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

[[noreturn]] void fail(const std::string& field, const std::string& requirement,
                       const std::string& value) {
  throw std::invalid_argument(field + ": must be " + requirement + " (value: " + value + ")");
}

template <class T>
void require(bool ok, const std::string& field, const char* requirement, const T& value) {
  if (!ok) fail(field, requirement, to_text(value));
}

bool finite(double x) noexcept {
  return std::isfinite(x);
}

/// QuadSettings.exposure_s is float32, but exposures are whole clock counts set in (at least)
/// nanoseconds: read the nearest whole nanosecond when float rounding explains the difference
/// (1e-3f → 1e-3 s exactly, so f·T stays integral for orthogonal pairs, seed 002 Eq. 6), else
/// the float value as it is.
double exposure_of(const msgs::QuadSettings& s) noexcept {
  const double t = double(s.exposure_s);
  const double ns = std::nearbyint(t * 1e9) * 1e-9;
  const double ulp =
      double(std::nextafter(s.exposure_s, std::numeric_limits<float>::infinity())) - t;
  return std::fabs(ns - t) <= ulp ? ns : t;
}

void validate_waveform(const WaveformSpec& w, const std::string& field) {
  require(w.shape == WaveformShape::sine || w.shape == WaveformShape::square ||
              w.shape == WaveformShape::triangle,
          field + ".shape", "sine, square or triangle", int(w.shape));
  require(w.harmonics >= 1 && w.harmonics <= detail::kMaxHarmonic, field + ".harmonics", "1..31",
          w.harmonics);
  require(finite(w.duty_cycle) && w.duty_cycle > 0.0 && w.duty_cycle < 1.0, field + ".duty_cycle",
          "in (0, 1)", w.duty_cycle);
}

void validate_sensor(const SensorSpec& s, const std::string& f) {
  validate_waveform(s.light_waveform, f + ".light_waveform");
  validate_waveform(s.sensor_waveform, f + ".sensor_waveform");
  require(finite(s.electrons_per_unit_per_s) && s.electrons_per_unit_per_s >= 0,
          f + ".electrons_per_unit_per_s", ">= 0 and finite", s.electrons_per_unit_per_s);
  require(finite(s.ambient_electrons_per_s) && s.ambient_electrons_per_s >= 0,
          f + ".ambient_electrons_per_s", ">= 0 and finite", s.ambient_electrons_per_s);
  require(finite(s.full_well_electrons) && s.full_well_electrons > 0, f + ".full_well_electrons",
          "> 0 and finite", s.full_well_electrons);
  require(finite(s.conversion_gain_e_per_dn) && s.conversion_gain_e_per_dn > 0,
          f + ".conversion_gain_e_per_dn", "> 0 and finite", s.conversion_gain_e_per_dn);
  require(finite(s.read_noise_electrons) && s.read_noise_electrons >= 0,
          f + ".read_noise_electrons", ">= 0 and finite", s.read_noise_electrons);
  require(s.adc_bits >= 1 && s.adc_bits <= 16, f + ".adc_bits", "1..16", s.adc_bits);
  const double max_dn = double((1u << s.adc_bits) - 1u);
  require(finite(s.black_level_dn) && s.black_level_dn >= 0 && s.black_level_dn <= max_dn,
          f + ".black_level_dn", "in [0, 2^adc_bits - 1]", s.black_level_dn);
  require(finite(s.fpn_phase_rad) && s.fpn_phase_rad >= 0 && s.fpn_phase_rad <= std::numbers::pi,
          f + ".fpn_phase_rad", "in [0, pi]", s.fpn_phase_rad);
  require(finite(s.fpn_amplitude) && s.fpn_amplitude >= 0 && s.fpn_amplitude <= 0.5,
          f + ".fpn_amplitude", "in [0, 0.5]", s.fpn_amplitude);
  require(finite(s.fpn_correlation_px) && s.fpn_correlation_px >= 0 && s.fpn_correlation_px <= 64,
          f + ".fpn_correlation_px", "in [0, 64]", s.fpn_correlation_px);
  require(finite(s.thermal_drift_rad_per_s) && std::fabs(s.thermal_drift_rad_per_s) <= 100,
          f + ".thermal_drift_rad_per_s", "in [-100, 100]", s.thermal_drift_rad_per_s);
  require(finite(s.thermal_drift_tau_s) && s.thermal_drift_tau_s > 0, f + ".thermal_drift_tau_s",
          "> 0 and finite", s.thermal_drift_tau_s);
  require(finite(s.outlier_probability) && s.outlier_probability >= 0 && s.outlier_probability <= 1,
          f + ".outlier_probability", "in [0, 1]", s.outlier_probability);
  require(finite(s.clock_offset_ppm) && std::fabs(s.clock_offset_ppm) <= 1000,
          f + ".clock_offset_ppm", "in [-1000, 1000]", s.clock_offset_ppm);
}

/// White Gaussian noise blurred by a separable Gaussian of σ_b = ℓ/√2 (so the field's
/// autocorrelation is exp(−Δ²/(2ℓ²)), ℓ = correlation_px), computed on a padded domain so the
/// field is stationary up to the border, then normalised to zero mean and unit RMS.
std::vector<double> smooth_unit_field(std::uint32_t width, std::uint32_t height,
                                      double correlation_px, std::uint64_t key) {
  detail::Xoshiro256pp rng(key);
  const double sigma = correlation_px / std::numbers::sqrt2;
  const int radius = sigma > 0 ? int(std::ceil(3.0 * sigma)) : 0;
  const std::size_t pw = width + 2 * radius, ph = height + 2 * radius;
  std::vector<double> white(pw * ph);
  for (double& v : white) v = detail::standard_normal(rng);
  std::vector<double> field(std::size_t(width) * height);
  if (radius == 0) {
    field = white;
  } else {
    std::vector<double> kernel(2 * radius + 1);
    for (int i = -radius; i <= radius; ++i)
      kernel[i + radius] = std::exp(-0.5 * double(i) * i / (sigma * sigma));
    std::vector<double> rows(width * ph);  // blurred along x: width × padded height
    for (std::size_t y = 0; y < ph; ++y)
      for (std::size_t x = 0; x < width; ++x) {
        double acc = 0;
        for (int i = 0; i <= 2 * radius; ++i) acc += kernel[i] * white[y * pw + x + i];
        rows[y * width + x] = acc;
      }
    for (std::size_t y = 0; y < height; ++y)
      for (std::size_t x = 0; x < width; ++x) {
        double acc = 0;
        for (int i = 0; i <= 2 * radius; ++i) acc += kernel[i] * rows[(y + i) * width + x];
        field[y * width + x] = acc;
      }
  }
  double mean = 0;
  for (double v : field) mean += v;
  mean /= double(field.size());
  double power = 0;
  for (double& v : field) {
    v -= mean;
    power += v * v;
  }
  const double rms = std::sqrt(power / double(field.size()));
  for (double& v : field) v = rms > 0 ? v / rms : 0.0;
  return field;
}

/// One AC term of a quad: sensor harmonic hS × light harmonic hL of light `light`.
struct ComponentPlan {
  std::uint32_t light = 0;
  std::uint32_t sensor_harmonic = 0;
  std::uint32_t light_harmonic = 0;
  double sensor_hz = 0;    // f_S' [Hz] (with this device's clock offset)
  double light_hz = 0;     // f_L' [Hz] (with the light device's clock offset)
  double beat_hz = 0;      // Δ0 = hS f_S' − hL f_L' [Hz] (static returns)
  double rotation_hz = 0;  // Δ0 for free-running (other device) light, 0 if synchronous
  std::complex<double> coefficient = 0;  // κ
};

/// Which pixel field a component needs (components with equal keys share one field).
struct FieldKey {
  std::uint32_t light, sensor_harmonic, light_harmonic;
  double sensor_hz, light_hz, exposure_s;
  std::uint32_t scheme, steps;
  double moving_start_s;  // quad start if the light has moving returns, else 0
  bool moving;
  bool operator==(const FieldKey&) const = default;
};

}  // namespace

/// What expose() hands to the rows (all of it lives on expose()'s stack).
struct SensorExposeJob {
  std::uint64_t frame_index;
  std::uint16_t* images;
  const std::complex<float>* rotated;
  const bool* use_mean;
};
class SensorRowPool;

struct SensorModel::Impl {
  // ---- configuration (constructor) ----
  SensorSpec spec;
  std::uint32_t camera = 0;
  std::uint32_t width = 0, height = 0;
  std::size_t pixels = 0;
  std::uint64_t seed = 0;
  double base_frequency_hz = 0;
  std::uint32_t light_count = 0;
  std::array<std::int32_t, kMaxLights> light_device{};  // Scene::lights[l].device
  std::array<double, detail::kMaxHarmonic + 1> light_c{}, sensor_c{};
  std::vector<float> gain, delay_s;  // fixed pattern
  std::uint16_t max_dn = 0;

  // ---- precomputed (precompute) ----
  struct Component {
    std::uint32_t field;
    std::uint32_t sensor_harmonic;
    double sensor_hz;
    double rotation_hz;
    std::complex<double> coefficient;
  };
  struct Quad {
    double start_s = 0;
    double sensor_hz = 0;
    std::uint32_t first = 0, count = 0;  // components
  };
  std::vector<Quad> quads;
  std::vector<Component> components;
  std::vector<double> mean;                 // [e], quads × pixels (expected_dn, exact)
  std::vector<float> mean_f;                // the same in float: what expose() streams
  std::vector<float> dc;                    // [e], quads × pixels
  std::vector<std::complex<float>> fields;  // field × pixels
  bool prepared = false;

  // ---- incremental precompute (fields of the previous precompute that stay valid) ----
  /// The start-independent part of one field family (FieldKey less the start): per pixel
  ///   A(p) = g_p·e^{i hS 2π f_S' d_p}·Γ_hS(Δ0)·(Σ_static returns H_r(ν) + H_binned(ν)),
  /// which depends only on the key, the fixed pattern and the pixel's static returns and bins,
  /// never on start times (those enter the coefficients κ and the moving returns' rotation).
  struct StaticField {
    FieldKey key;                                 // moving_start_s = 0, moving = false
    std::vector<std::complex<double>> per_pixel;  // A(p)
    /// This precompute's moving returns of the key's light, pixel ascending: per return the
    /// start-independent g_p·e^{i hS 2π f_S' d_p}·H_r(ν)·Γ_hS(Δ_r) and its Doppler shift [Hz]
    /// (a field at start t0 adds Σ term·e^{i2π doppler (t0 − t_first)} to A(p)).
    struct MovingTerm {
      std::size_t pixel;
      double doppler_hz;
      std::complex<double> term;
    };
    std::vector<MovingTerm> moving;
  };
  bool incremental = true;
  std::vector<StaticField> static_fields;  // of the previous precompute
  /// The previous precompute's transient (static returns and bins decide which A(p) are reusable).
  std::vector<PathReturn> previous_returns;
  std::vector<std::uint32_t> previous_return_begin;
  std::vector<float> previous_bins;
  std::vector<std::uint8_t> previous_bin_lights;
  double previous_bin_start_m = 0, previous_bin_width_m = 0;
  std::uint32_t previous_bin_count = 0;
  std::size_t last_recomputed_pixels = 0;  // static-part pixel evaluations of the last precompute

  void reusable_pixels(const TransientImage& image, std::vector<std::uint8_t>& reusable) const;
  std::complex<double> static_value(const FieldKey& key, const TransientImage& image, std::size_t p,
                                    std::complex<double> static_factor) const noexcept;
  const StaticField& static_part(const FieldKey& key, const TransientImage& image,
                                 const detail::PhaseSchemeTable& table, double beat_hz,
                                 double exposure, const std::vector<std::uint8_t>& reusable,
                                 std::vector<StaticField>& previous,
                                 std::vector<StaticField>& fresh);

  std::unique_ptr<SensorRowPool> pool;  // extra threads (set_thread_count); null = the caller alone

  std::uint32_t expose_rows(const SensorExposeJob& job, std::uint32_t row_begin_index,
                            std::uint32_t row_end_index) const noexcept;

  double clocked(double hz, double ppm) const noexcept { return hz * (1.0 + ppm * 1e-6); }

  /// Light l is "ours": same device, so its modulation restarts in phase with our gate at every
  /// exposure start (core/doppler.hpp model). Other devices run free (beats over scene time).
  bool synchronous(std::uint32_t l) const noexcept {
    return light_device[l] == std::int32_t(camera);
  }

  /// DC coefficient per light (electrons per (T·k·S_0·H_l(0))) and the AC components of a quad.
  void plan_quad(const QuadDrive& q, std::array<double, kMaxLights>& dc_coefficient,
                 std::vector<ComponentPlan>& out,
                 const std::array<bool, kMaxLights>& moving) const {
    out.clear();
    dc_coefficient.fill(0.0);
    const double exposure = exposure_of(q.sensor);
    const double k = spec.electrons_per_unit_per_s;
    const double fs = clocked(q.sensor.sensor_frequency_hz, spec.clock_offset_ppm);
    const auto table =
        detail::phase_scheme_table(PhaseScheme(q.sensor.phase_scheme), q.sensor.phase_steps);
    for (std::uint32_t l = 0; l < light_count; ++l) {
      if (light_device[l] < 0) {  // an ambient lamp: always on, unmodulated, full power
        dc_coefficient[l] = 1.0;
        continue;
      }
      const LightDrive& d = q.lights[l];
      if (!d.on || d.amplitude <= 0.0f) continue;
      const double a = double(d.amplitude);
      dc_coefficient[l] = a * light_c[0];
      if (d.frequency_hz <= 0.0 || fs <= 0.0) continue;  // constant light or constant gate
      const double fl = clocked(d.frequency_hz, d.clock_offset_ppm);
      double reference = 0;
      for (std::uint32_t h = 1; h <= detail::kMaxHarmonic; ++h)
        reference = std::max(reference, std::fabs(sensor_c[h] * light_c[h]) *
                                            std::abs(detail::scheme_factor(table, h)));
      if (reference == 0) reference = 1;
      for (std::uint32_t hs = 1; hs <= detail::kMaxHarmonic; ++hs) {
        if (sensor_c[hs] == 0) continue;
        const std::complex<double> scheme = detail::scheme_factor(table, hs);
        for (std::uint32_t hl = 1; hl <= detail::kMaxHarmonic; ++hl) {
          if (light_c[hl] == 0) continue;
          const double beat = hs * fs - hl * fl;
          // |Γ| ≤ n/(π|Δ|T) for a beat (each of the n sub-exposures contributes at most
          // 1/(π|Δ|T)); = |F_h| for static light; ≤ 1 for moving returns.
          double attenuation = 1.0;
          if (beat != 0.0)
            attenuation = std::min(
                1.0, double(table.count) / (std::numbers::pi * std::fabs(beat) * exposure));
          else if (!moving[l])
            attenuation = std::abs(scheme);
          if (std::fabs(sensor_c[hs] * light_c[hl]) * attenuation <=
              kNegligibleComponent * reference)
            continue;
          ComponentPlan c;
          c.light = l;
          c.sensor_harmonic = hs;
          c.light_harmonic = hl;
          c.sensor_hz = fs;
          c.light_hz = fl;
          c.beat_hz = beat;
          c.rotation_hz = synchronous(l) ? 0.0 : beat;
          // κ = 2·T·k·a·S_hS·L_hL·e^{i hS ψ}·e^{−i hL φ_l} (·e^{i2πΔ0 t0} for free-running light)
          double phase = hs * q.sensor.phase_rad - hl * d.phase_rad;
          if (!synchronous(l)) phase += kTwoPi * std::fmod(beat * q.start_s, 1.0);
          c.coefficient = std::polar(2.0 * exposure * k * a * sensor_c[hs] * light_c[hl], phase);
          out.push_back(c);
        }
      }
    }
  }

  void validate_quads(std::span<const QuadDrive> qs) const {
    require(!qs.empty() && qs.size() <= kMaxQuads, "quads.size()", "1..256", qs.size());
    for (std::size_t i = 0; i < qs.size(); ++i) {
      const std::string f = "quads[" + std::to_string(i) + "]";
      const auto& s = qs[i].sensor;
      require(finite(s.sensor_frequency_hz) && s.sensor_frequency_hz >= 0,
              f + ".sensor.sensor_frequency_hz", ">= 0 and finite", s.sensor_frequency_hz);
      require(finite(s.phase_rad), f + ".sensor.phase_rad", "finite", s.phase_rad);
      require(std::isfinite(s.exposure_s) && s.exposure_s > 0 && s.exposure_s <= 10,
              f + ".sensor.exposure_s", "in (0, 10] s", s.exposure_s);
      require(s.phase_scheme <= 2, f + ".sensor.phase_scheme", "0, 1 or 2", s.phase_scheme);
      require(
          s.phase_scheme == 0 || (s.phase_steps >= 1 && s.phase_steps <= detail::kMaxPhaseSteps),
          f + ".sensor.phase_steps", "1..64", s.phase_steps);
      require(finite(qs[i].start_s), f + ".start_s", "finite", qs[i].start_s);
      for (std::uint32_t l = 0; l < kMaxLights; ++l) {
        const auto& d = qs[i].lights[l];
        const std::string g = f + ".lights[" + std::to_string(l) + "]";
        require(finite(d.frequency_hz) && d.frequency_hz >= 0, g + ".frequency_hz",
                ">= 0 and finite", d.frequency_hz);
        require(finite(d.phase_rad), g + ".phase_rad", "finite", d.phase_rad);
        require(std::isfinite(d.amplitude) && d.amplitude >= 0 && d.amplitude <= 1,
                g + ".amplitude", "in [0, 1]", d.amplitude);
        require(finite(d.clock_offset_ppm) && std::fabs(d.clock_offset_ppm) <= 1000,
                g + ".clock_offset_ppm", "in [-1000, 1000]", d.clock_offset_ppm);
      }
    }
  }

  /// Common modulation delay of thermal drift at scene time t [s] (docs): the phase at the base
  /// frequency drifts at `rate` [rad/s] initially and saturates at rate·τ.
  double drift_delay(double t) const noexcept {
    const double rate = spec.thermal_drift_rad_per_s;
    if (rate == 0.0) return 0.0;
    const double tau = spec.thermal_drift_tau_s;
    const double tt = t > 0 ? t : 0.0;
    return rate / (kTwoPi * base_frequency_hz) * tau * -std::expm1(-tt / tau);
  }
};

/// A fixed set of worker threads that share expose()'s rows with the calling thread: blocks of
/// kRowsPerTask rows handed out by an atomic counter. Waking and waiting use one mutex and two
/// condition variables (no allocation per run). One run at a time (expose() is not re-entrant).
class SensorRowPool {
 public:
  explicit SensorRowPool(unsigned workers) {
    threads_.reserve(workers);
    for (unsigned i = 0; i < workers; ++i) threads_.emplace_back([this] { work(); });
  }
  ~SensorRowPool() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }
  SensorRowPool(const SensorRowPool&) = delete;
  SensorRowPool& operator=(const SensorRowPool&) = delete;
  unsigned workers() const noexcept { return unsigned(threads_.size()); }

  std::uint32_t run(const SensorModel::Impl& model, const SensorExposeJob& job) noexcept {
    {
      std::lock_guard lock(mutex_);
      model_ = &model;
      job_ = &job;
      next_.store(0, std::memory_order_relaxed);
      saturated_.store(0, std::memory_order_relaxed);
      active_ = std::uint32_t(threads_.size());
      ++generation_;
    }
    wake_.notify_all();
    take_rows();
    std::unique_lock lock(mutex_);
    done_.wait(lock, [this] { return active_ == 0; });
    return saturated_.load(std::memory_order_relaxed);
  }

 private:
  static constexpr std::uint32_t kRowsPerTask = 8;

  void take_rows() noexcept {
    const std::uint32_t rows = model_->height;
    std::uint32_t saturated = 0;
    for (;;) {
      const std::uint32_t begin = next_.fetch_add(kRowsPerTask, std::memory_order_relaxed);
      if (begin >= rows) break;
      saturated += model_->expose_rows(*job_, begin, std::min(rows, begin + kRowsPerTask));
    }
    saturated_.fetch_add(saturated, std::memory_order_relaxed);
  }

  void work() noexcept {
    std::uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      take_rows();
      std::lock_guard lock(mutex_);
      if (--active_ == 0) done_.notify_one();
    }
  }

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  bool stop_ = false;
  std::uint64_t generation_ = 0;
  std::uint32_t active_ = 0;
  const SensorModel::Impl* model_ = nullptr;
  const SensorExposeJob* job_ = nullptr;
  std::atomic<std::uint32_t> next_{0};
  std::atomic<std::uint32_t> saturated_{0};
};

SensorModel::SensorModel(const Scene& scene, std::uint32_t camera) : impl_(new Impl) {
  require(camera < scene.cameras.size(), "camera", "an index into cameras", camera);
  const CameraSpec& cam = scene.cameras[camera];
  const std::string f = "cameras[" + std::to_string(camera) + "]";
  require(cam.width >= 1 && cam.width <= 8192, f + ".width", "1..8192", cam.width);
  require(cam.height >= 1 && cam.height <= 8192, f + ".height", "1..8192", cam.height);
  require(finite(cam.capture.base_frequency_hz) && cam.capture.base_frequency_hz > 0,
          f + ".capture.base_frequency_hz", "> 0 and finite", cam.capture.base_frequency_hz);
  validate_sensor(cam.sensor, f + ".sensor");

  Impl& m = *impl_;
  m.spec = cam.sensor;
  m.camera = camera;
  m.width = cam.width;
  m.height = cam.height;
  m.pixels = std::size_t(cam.width) * cam.height;
  m.seed = scene.render.seed;
  m.base_frequency_hz = cam.capture.base_frequency_hz;
  m.light_count = std::uint32_t(std::min<std::size_t>(scene.lights.size(), kMaxLights));
  for (std::uint32_t l = 0; l < m.light_count; ++l) m.light_device[l] = scene.lights[l].device;
  m.light_c = detail::waveform_coefficients(m.spec.light_waveform);
  m.sensor_c = detail::waveform_coefficients(m.spec.sensor_waveform);
  m.max_dn = std::uint16_t((1u << m.spec.adc_bits) - 1u);

  // The fixed pattern belongs to the device: keyed by fpn_seed (or the sensor_id), never by the
  // noise seed or the camera's index in this scene.
  const std::uint64_t device_key =
      m.spec.fpn_seed != 0 ? m.spec.fpn_seed : (kDeviceKeyFromSensorId ^ cam.sensor_id);
  const auto g = smooth_unit_field(m.width, m.height, m.spec.fpn_correlation_px,
                                   detail::hash_key({device_key, kStreamGain}));
  const auto d = smooth_unit_field(m.width, m.height, m.spec.fpn_correlation_px,
                                   detail::hash_key({device_key, kStreamDelay}));
  m.gain.resize(m.pixels);
  m.delay_s.resize(m.pixels);
  const double delay_rms = m.spec.fpn_phase_rad / (kTwoPi * m.base_frequency_hz);
  for (std::size_t p = 0; p < m.pixels; ++p) {
    m.gain[p] = float(std::max(0.0, 1.0 + m.spec.fpn_amplitude * g[p]));
    m.delay_s[p] = float(delay_rms * d[p]);
  }
}

SensorModel::~SensorModel() = default;
SensorModel::SensorModel(SensorModel&&) noexcept = default;
SensorModel& SensorModel::operator=(SensorModel&&) noexcept = default;

namespace {

bool same_return(const PathReturn& a, const PathReturn& b) noexcept {
  return a.path_length_m == b.path_length_m && a.weight == b.weight &&
         a.path_rate_mps == b.path_rate_mps && a.sigma_m == b.sigma_m && a.decay_m == b.decay_m &&
         a.light == b.light && a.kind == b.kind;
}

/// reusable[p] = 1 where pixel p's static returns and bins equal those of the previous
/// precompute (so every A(p) of an unchanged key can be kept).
}  // namespace

void SensorModel::Impl::reusable_pixels(const TransientImage& image,
                                        std::vector<std::uint8_t>& reusable) const {
  const Impl& m = *this;
  const bool same_bins_layout =
      image.bin_count == m.previous_bin_count && image.bin_lights == m.previous_bin_lights &&
      image.bin_start_m == m.previous_bin_start_m && image.bin_width_m == m.previous_bin_width_m &&
      image.bins.size() == m.previous_bins.size();
  if (!same_bins_layout || m.previous_return_begin.size() != m.pixels + 1) return;
  for (std::size_t p = 0; p < m.pixels; ++p) {
    std::uint32_t a = image.return_begin[p], b = m.previous_return_begin[p];
    const std::uint32_t a_end = image.return_begin[p + 1], b_end = m.previous_return_begin[p + 1];
    bool same = true;
    while (same) {  // the static returns, in order
      while (a < a_end && image.returns[a].path_rate_mps != 0.0f) ++a;
      while (b < b_end && m.previous_returns[b].path_rate_mps != 0.0f) ++b;
      if (a == a_end || b == b_end) {
        same = a == a_end && b == b_end;
        break;
      }
      same = same_return(image.returns[a++], m.previous_returns[b++]);
    }
    for (std::size_t c = 0; same && c < image.bin_lights.size(); ++c) {
      const std::size_t first = (c * m.pixels + p) * image.bin_count;
      same = std::equal(image.bins.begin() + first, image.bins.begin() + first + image.bin_count,
                        m.previous_bins.begin() + first);
    }
    reusable[p] = same ? 1 : 0;
  }
}

/// A(p) of pixel p (SensorModel::Impl::StaticField).
std::complex<double> SensorModel::Impl::static_value(
    const FieldKey& key, const TransientImage& image, std::size_t p,
    std::complex<double> static_factor) const noexcept {
  const Impl& m = *this;
  const double nu = key.light_harmonic * key.light_hz;
  std::complex<double> h = binned_characteristic(image, p, key.light, nu);
  for (std::uint32_t r = image.return_begin[p]; r < image.return_begin[p + 1]; ++r) {
    const PathReturn& ret = image.returns[r];
    if (ret.light == key.light && ret.path_rate_mps == 0.0f) h += characteristic(ret, nu);
  }
  const double fpn_phase = kTwoPi * key.sensor_harmonic * key.sensor_hz * double(m.delay_s[p]);
  return double(m.gain[p]) * std::polar(1.0, fpn_phase) * (h * static_factor);
}

/// The static part of `key` for this precompute: taken from `fresh` if another quad already
/// made it, else built from the previous precompute's entry (recomputing only pixels that are
/// not `reusable`) or from scratch, and appended to `fresh`.
const SensorModel::Impl::StaticField& SensorModel::Impl::static_part(
    const FieldKey& key, const TransientImage& image, const detail::PhaseSchemeTable& table,
    double beat_hz, double exposure, const std::vector<std::uint8_t>& reusable,
    std::vector<StaticField>& previous, std::vector<StaticField>& fresh) {
  Impl& m = *this;
  for (const auto& f : fresh)
    if (f.key == key) return f;
  const std::complex<double> static_factor =
      detail::beat_scheme_factor(table, key.sensor_harmonic, beat_hz, exposure);
  auto old = std::find_if(previous.begin(), previous.end(),
                          [&](const SensorModel::Impl::StaticField& f) { return f.key == key; });
  if (old != previous.end()) {
    fresh.push_back(std::move(*old));
    previous.erase(old);
    auto& a = fresh.back().per_pixel;
    for (std::size_t p = 0; p < m.pixels; ++p)
      if (!reusable[p]) {
        a[p] = static_value(key, image, p, static_factor);
        ++m.last_recomputed_pixels;
      }
  } else {
    fresh.push_back({key, std::vector<std::complex<double>>(m.pixels), {}});
    auto& a = fresh.back().per_pixel;
    for (std::size_t p = 0; p < m.pixels; ++p) a[p] = static_value(key, image, p, static_factor);
    m.last_recomputed_pixels += m.pixels;
  }
  // Moving returns change every frame: always evaluated (their exposure factor once per key,
  // not once per quad start).
  auto& moving = fresh.back().moving;
  moving.clear();
  const double nu = key.light_harmonic * key.light_hz;
  for (std::size_t p = 0; p < m.pixels; ++p) {
    std::complex<double> fpn{};
    bool fpn_ready = false;
    for (std::uint32_t r = image.return_begin[p]; r < image.return_begin[p + 1]; ++r) {
      const PathReturn& ret = image.returns[r];
      if (ret.light != key.light || ret.path_rate_mps == 0.0f) continue;
      if (!fpn_ready) {
        fpn = double(m.gain[p]) *
              std::polar(1.0, kTwoPi * key.sensor_harmonic * key.sensor_hz * double(m.delay_s[p]));
        fpn_ready = true;
      }
      const double doppler = nu * double(ret.path_rate_mps) / core::kSpeedOfLight;
      const double beat = beat_hz + doppler;  // Δ_r: received frequency f_L'(1 − L'/c)
      moving.push_back(
          {p, doppler,
           fpn * (characteristic(ret, nu) *
                  detail::beat_scheme_factor(table, key.sensor_harmonic, beat, exposure))});
    }
  }
  return fresh.back();
}

void SensorModel::precompute(const TransientImage& image, std::span<const QuadDrive> quad_drives) {
  Impl& m = *impl_;
  m.prepared = false;
  require(image.width == m.width && image.height == m.height, "transient.width x height",
          "the camera's resolution",
          std::to_string(image.width) + "x" + std::to_string(image.height));
  require(image.return_begin.size() == m.pixels + 1, "transient.return_begin.size()", "pixels + 1",
          image.return_begin.size());
  require(image.return_begin.back() <= image.returns.size(), "transient.return_begin.back()",
          "<= returns.size()", image.return_begin.back());
  for (std::size_t p = 0; p < m.pixels; ++p)
    require(image.return_begin[p] <= image.return_begin[p + 1], "transient.return_begin",
            "non-decreasing", p);
  require(image.bins.size() == image.bin_lights.size() * m.pixels * image.bin_count,
          "transient.bins.size()", "bin_lights.size() x pixels x bin_count", image.bins.size());
  require(image.bin_count == 0 || (finite(image.bin_width_m) && image.bin_width_m > 0),
          "transient.bin_width_m", "> 0", image.bin_width_m);
  std::array<bool, kMaxLights> moving{};
  for (const PathReturn& r : image.returns) {
    require(r.light < m.light_count, "transient.returns[].light", "an index into lights (< 8)",
            int(r.light));
    // (the message is built only on failure: four to_string per return were a tenth of a
    // moving frame)
    if (!(std::isfinite(r.path_length_m) && std::isfinite(r.path_rate_mps) &&
          std::isfinite(r.sigma_m) && std::isfinite(r.decay_m)))
      fail("transient.returns[].path_length_m/path_rate_mps/sigma_m/decay_m", "finite",
           std::to_string(r.path_length_m) + "/" + std::to_string(r.path_rate_mps) + "/" +
               std::to_string(r.sigma_m) + "/" + std::to_string(r.decay_m));
    // (|w| ≤ 1e12 a.u. is ~1e13 times any full well at default gains; keeps float fields finite)
    require(std::isfinite(r.weight) && std::fabs(r.weight) <= kMaxWeight,
            "transient.returns[].weight", "finite with |w| <= 1e12", r.weight);
    if (r.path_rate_mps != 0.0f) moving[r.light] = true;
  }
  for (std::uint8_t l : image.bin_lights)
    require(l < m.light_count, "transient.bin_lights[]", "an index into lights", int(l));
  for (float w : image.bins)
    require(std::isfinite(w) && std::fabs(w) <= kMaxWeight, "transient.bins[]",
            "finite with |w| <= 1e12", w);
  m.validate_quads(quad_drives);

  const std::size_t nq = quad_drives.size();
  const double k = m.spec.electrons_per_unit_per_s;
  // The transient is the scene at the start of the set's first exposure (the simulator renders
  // each frame at its start): moving returns are carried over start_s − first_start_s. So the
  // time base of start_s is free (absolute or frame-relative); TransientImage::time_s is not used.
  double first_start_s = quad_drives[0].start_s;
  for (const QuadDrive& q : quad_drives) first_start_s = std::min(first_start_s, q.start_s);
  m.quads.assign(nq, {});
  m.components.clear();
  std::vector<FieldKey> keys;
  // Field f = static part A (static_parts[f] indexes `fresh`) + sparse corrections of the
  // pixels with moving returns (pixel ascending): no dense copy per field.
  struct Correction {
    std::size_t pixel;
    std::complex<double> value;
  };
  std::vector<std::size_t> static_parts;
  std::vector<std::vector<Correction>> corrections;
  m.mean.assign(nq * m.pixels, 0.0);
  m.dc.assign(nq * m.pixels, 0.0f);
  std::vector<ComponentPlan> plan;
  std::array<double, kMaxLights> dc_coefficient{};
  std::vector<std::complex<double>> dc_light(m.pixels);  // H_l(0) per pixel, reused

  // Which pixels' static parts of the previous precompute stay valid: same static returns (in
  // order, every member) and same bins. Start times and moving returns do not enter A(p).
  std::vector<Impl::StaticField> previous;
  previous.swap(m.static_fields);
  std::vector<std::uint8_t> reusable(m.pixels, 0);
  if (m.incremental && !previous.empty())
    m.reusable_pixels(image, reusable);
  else
    previous.clear();
  std::vector<Impl::StaticField> fresh;
  fresh.reserve(64);
  m.last_recomputed_pixels = 0;

  // H_l(0) per light and pixel once (all quads share it).
  std::vector<std::vector<double>> zeroth(m.light_count);
  for (std::uint32_t l = 0; l < m.light_count; ++l) {
    zeroth[l].resize(m.pixels);
    for (std::size_t p = 0; p < m.pixels; ++p)
      zeroth[l][p] = characteristic(image, p, l, 0.0).real();
  }

  for (std::size_t qi = 0; qi < nq; ++qi) {
    const QuadDrive& q = quad_drives[qi];
    const double exposure = exposure_of(q.sensor);
    m.plan_quad(q, dc_coefficient, plan, moving);
    Impl::Quad& quad = m.quads[qi];
    quad.start_s = q.start_s;
    quad.sensor_hz = m.clocked(q.sensor.sensor_frequency_hz, m.spec.clock_offset_ppm);
    quad.first = std::uint32_t(m.components.size());
    quad.count = std::uint32_t(plan.size());
    require(m.components.size() + plan.size() <= kMaxComponentsTotal,
            "quads (AC components over all quads)", "<= 4096", m.components.size() + plan.size());

    // DC: e = T·g_p·S_0·(ambient + k·Σ_l coefficient_l·H_l(0)).
    double* mean = m.mean.data() + qi * m.pixels;
    float* dc = m.dc.data() + qi * m.pixels;
    const double s0 = m.sensor_c[0];
    for (std::size_t p = 0; p < m.pixels; ++p) {
      double light = 0;
      for (std::uint32_t l = 0; l < m.light_count; ++l)
        if (dc_coefficient[l] != 0) light += dc_coefficient[l] * zeroth[l][p];
      const double e =
          exposure * double(m.gain[p]) * s0 * (m.spec.ambient_electrons_per_s + k * light);
      mean[p] = e;
      dc[p] = float(e);
    }

    const auto table =
        detail::phase_scheme_table(PhaseScheme(q.sensor.phase_scheme), q.sensor.phase_steps);
    for (const ComponentPlan& c : plan) {
      const bool mv = moving[c.light];
      const std::uint32_t scheme = q.sensor.phase_scheme;
      const std::uint32_t steps = scheme == 0 ? 1 : q.sensor.phase_steps;
      const FieldKey key{c.light,
                         c.sensor_harmonic,
                         c.light_harmonic,
                         c.sensor_hz,
                         c.light_hz,
                         exposure,
                         scheme,
                         steps,
                         mv ? q.start_s : 0.0,
                         mv};
      std::size_t field = 0;
      while (field < keys.size() && !(keys[field] == key)) ++field;
      if (field == keys.size()) {
        // X(p) = A(p) + g_p·e^{i hS 2π f_S' d_p}·Σ_moving returns H_r(hL f_L')·Γ_hS(Δ_r)·
        //        e^{i2π(Δ_r − Δ0)(t0 − t_first)}   (A: the static part, StaticField)
        keys.push_back(key);
        FieldKey base = key;
        base.moving_start_s = 0;
        base.moving = false;
        const Impl::StaticField& part =
            m.static_part(base, image, table, c.beat_hz, exposure, reusable, previous, fresh);
        static_parts.push_back(std::size_t(&part - fresh.data()));
        corrections.emplace_back();
        if (mv) {
          auto& moving_terms = corrections.back();
          const double carried_s = q.start_s - first_start_s;
          for (auto t = part.moving.begin(); t != part.moving.end();) {
            const std::size_t p = t->pixel;
            std::complex<double> x = part.per_pixel[p];
            for (; t != part.moving.end() && t->pixel == p; ++t)
              x += t->term * std::polar(1.0, kTwoPi * t->doppler_hz * carried_s);
            moving_terms.push_back({p, x});
          }
        }
      }
      {
        const auto& a = fresh[static_parts[field]].per_pixel;
        const auto& moving_terms = corrections[field];
        auto next = moving_terms.begin();
        for (std::size_t p = 0; p < m.pixels; ++p) {
          std::complex<double> x = a[p];
          if (next != moving_terms.end() && next->pixel == p) x = (next++)->value;
          mean[p] += c.coefficient.real() * x.real() - c.coefficient.imag() * x.imag();
        }
      }
      m.components.push_back(
          {std::uint32_t(field), c.sensor_harmonic, c.sensor_hz, c.rotation_hz, c.coefficient});
    }
  }
  m.fields.resize(keys.size() * m.pixels);
  for (std::size_t f = 0; f < keys.size(); ++f) {
    const auto& a = fresh[static_parts[f]].per_pixel;
    std::complex<float>* out = m.fields.data() + f * m.pixels;
    for (std::size_t p = 0; p < m.pixels; ++p) out[p] = std::complex<float>(a[p]);
    for (const Correction& d : corrections[f]) out[d.pixel] = std::complex<float>(d.value);
  }
  m.static_fields.clear();
  if (m.incremental) {
    m.static_fields = std::move(fresh);
    m.previous_returns = image.returns;
    m.previous_return_begin = image.return_begin;
    m.previous_bins = image.bins;
    m.previous_bin_lights = image.bin_lights;
    m.previous_bin_start_m = image.bin_start_m;
    m.previous_bin_width_m = image.bin_width_m;
    m.previous_bin_count = image.bin_count;
  }
  m.mean_f.assign(m.mean.begin(), m.mean.end());
  m.prepared = true;
}

void SensorModel::expose(std::uint64_t frame_index, std::span<const QuadDrive> quad_drives,
                         std::span<std::uint16_t> quad_images, ExposureInfo* info) const noexcept {
  const Impl& m = *impl_;
  ExposureInfo local;
  ExposureInfo& out = info ? *info : local;
  out = ExposureInfo{};
  const std::size_t nq = m.quads.size();
  if (!m.prepared || quad_drives.size() != nq || quad_images.size() < nq * m.pixels) return;
  out.valid = true;

  // The take's synchronisation glitch (seed 000 Sec. 6 outliers): one phase slip for all quads.
  double glitch_delay = 0;
  if (m.spec.outlier_probability > 0) {
    detail::Xoshiro256pp rng(detail::hash_key({m.seed, m.camera, frame_index, kStreamGlitch}));
    const double draw = rng.uniform();
    const double magnitude = kGlitchMinRad + (kGlitchMaxRad - kGlitchMinRad) * rng.uniform();
    const double sign = rng.uniform() < 0.5 ? -1.0 : 1.0;
    if (draw < m.spec.outlier_probability) {
      out.outlier = true;
      out.glitch_phase_rad = sign * magnitude;
      glitch_delay = out.glitch_phase_rad / (kTwoPi * m.base_frequency_hz);
    }
  }
  out.drift_delay_s = m.drift_delay(quad_drives[0].start_s);

  // Rotated coefficients per component and whether a quad can read its precomputed mean.
  std::array<std::complex<float>, kMaxComponentsTotal> rotated;
  std::array<bool, kMaxQuads> use_mean{};
  for (std::size_t qi = 0; qi < nq; ++qi) {
    const Impl::Quad& quad = m.quads[qi];
    const double t0 = quad_drives[qi].start_s;
    const double delay = m.drift_delay(t0) + glitch_delay;
    const double dt = t0 - quad.start_s;
    bool identity = true;
    for (std::uint32_t c = quad.first; c < quad.first + quad.count; ++c) {
      const Impl::Component& comp = m.components[c];
      // Delay δ reads as extra path: phase +hS·2π f_S'·δ; beats advance by 2πΔ0·(t0 − t0_pre).
      const double phase = kTwoPi * (comp.sensor_harmonic * comp.sensor_hz * delay +
                                     std::fmod(comp.rotation_hz * dt, 1.0));
      if (phase != 0.0) identity = false;
      rotated[c] = std::complex<float>(comp.coefficient * std::polar(1.0, phase));
    }
    use_mean[qi] = identity;
  }

  SensorExposeJob job{frame_index, quad_images.data(), rotated.data(), use_mean.data()};
  out.saturated_pixels = m.pool ? m.pool->run(m, job) : m.expose_rows(job, 0, m.height);
}

/// Rows [row_begin_index, row_end_index) of every quad: means, noise, ADC. Returns the count of
/// saturated pixel·quads. Each (frame, quad, row) draws from its own generator, so the result
/// does not depend on which thread runs which rows. Rows go in groups of kLanes, one generator
/// per lane (sensor_sample.hpp): the group's means are laid out lane-interleaved, noised in
/// lockstep and written back row by row.
std::uint32_t SensorModel::Impl::expose_rows(const SensorExposeJob& job,
                                             std::uint32_t row_begin_index,
                                             std::uint32_t row_end_index) const noexcept {
  using detail::kLanes;
  const Impl& m = *this;
  const std::size_t nq = m.quads.size();
  const detail::SampleParams params = detail::sample_params(
      m.spec.conversion_gain_e_per_dn, m.spec.black_level_dn, m.spec.full_well_electrons,
      m.spec.read_noise_electrons, m.spec.shot_noise, m.max_dn);
  const std::size_t width = m.width;

  std::uint32_t saturated = 0;
  // Per group of kLanes rows of one quad and chunk of kChunk columns: means [e] and DN,
  // lane-interleaved ([x·kLanes + lane]), and one row's means being summed (33 KB of stack). The
  // lanes' generators carry over from chunk to chunk, so a row is one stream however it is cut.
  constexpr std::size_t kChunk = msgs::Limits::MAX_WIDTH;
  alignas(64) std::array<float, kLanes * kChunk> mu;
  alignas(64) std::array<std::uint16_t, kLanes * kChunk> dn;
  alignas(64) std::array<float, kChunk> row_mu;
  for (std::uint32_t row0 = row_begin_index; row0 < row_end_index; row0 += kLanes) {
    const unsigned active = std::min<unsigned>(kLanes, row_end_index - row0);
    if (active < kLanes) mu.fill(0.0f);  // the idle lanes read zeros
    for (std::size_t qi = 0; qi < nq; ++qi) {
      const Impl::Quad& quad = m.quads[qi];
      detail::LaneStreams rng;
      for (unsigned j = 0; j < active; ++j) {
        rng.set(j, detail::Xoshiro256pp(detail::hash_key(
                       {m.seed, m.camera, job.frame_index, qi, row0 + j, kStreamNoise})));
      }
      for (std::size_t x0 = 0; x0 < width; x0 += kChunk) {
        const std::size_t n = std::min(kChunk, width - x0);
        for (unsigned j = 0; j < active; ++j) {
          const std::size_t pixel0 = std::size_t(row0 + j) * width + x0;
          const float* row;
          if (job.use_mean[qi]) {
            row = m.mean_f.data() + qi * m.pixels + pixel0;
          } else {
            const float* dc = m.dc.data() + qi * m.pixels + pixel0;
            std::copy(dc, dc + n, row_mu.begin());
            for (std::uint32_t c = quad.first; c < quad.first + quad.count; ++c) {
              const std::complex<float>* field =
                  m.fields.data() + m.components[c].field * m.pixels + pixel0;
              const float re = job.rotated[c].real(), im = job.rotated[c].imag();
              for (std::size_t i = 0; i < n; ++i)
                row_mu[i] += re * field[i].real() - im * field[i].imag();
            }
            row = row_mu.data();
          }
          for (std::size_t i = 0; i < n; ++i) mu[i * kLanes + j] = row[i];
        }
        saturated += detail::sample_lanes(mu.data(), n, active, params, rng, dn.data());
        for (unsigned j = 0; j < active; ++j) {
          std::uint16_t* image = job.images + qi * m.pixels + std::size_t(row0 + j) * width + x0;
          for (std::size_t i = 0; i < n; ++i) image[i] = dn[i * kLanes + j];
        }
      }
    }
  }
  return saturated;
}

double SensorModel::expected_dn(std::size_t quad, std::size_t pixel) const noexcept {
  const Impl& m = *impl_;
  if (!m.prepared || quad >= m.quads.size() || pixel >= m.pixels) return 0.0;
  return m.mean[quad * m.pixels + pixel] / m.spec.conversion_gain_e_per_dn + m.spec.black_level_dn;
}

double SensorModel::zeroth_moment_gain(std::span<const QuadDrive> quads) const noexcept {
  const Impl& m = *impl_;
  std::uint32_t own = kMaxLights;
  for (std::uint32_t l = 0; l < m.light_count && own == kMaxLights; ++l)
    if (m.synchronous(l)) own = l;
  if (own == kMaxLights || quads.size() > kMaxQuads) return 0.0;

  // Electrons of quad q for a static Dirac of weight 1 a.u. at path 0 of the own light (H ≡ 1),
  // pixel gain 1, no fixed-pattern delay, no drift, no ambient.
  std::array<bool, kMaxLights> static_lights{};
  auto unit_electrons = [&](const QuadDrive& q) noexcept {
    std::array<double, kMaxLights> dc{};
    std::vector<ComponentPlan> plan;  // (this function may allocate: not a hot path)
    try {
      m.plan_quad(q, dc, plan, static_lights);
    } catch (...) {
      return 0.0;
    }
    const double exposure = exposure_of(q.sensor);
    const auto table =
        detail::phase_scheme_table(PhaseScheme(q.sensor.phase_scheme), q.sensor.phase_steps);
    double e = exposure * m.sensor_c[0] * m.spec.electrons_per_unit_per_s * dc[own];
    for (const ComponentPlan& c : plan) {
      if (c.light != own) continue;
      const auto g = detail::beat_scheme_factor(table, c.sensor_harmonic, c.beat_hz, exposure);
      e += (c.coefficient * g).real();
    }
    return e;
  };
  auto four_bucket_gain = [&](std::uint32_t frequency_index) noexcept {
    std::array<const QuadDrive*, 4> bucket{};
    for (const QuadDrive& q : quads) {
      if (q.sensor.frequency_index != frequency_index || !q.lights[own].on ||
          q.lights[own].frequency_hz <= 0)
        continue;
      const double turns = q.sensor.phase_rad / (std::numbers::pi / 2);
      const long slot = ((std::lround(turns) % 4) + 4) % 4;
      if (std::fabs(turns - std::round(turns)) < 1e-6 && !bucket[slot]) bucket[slot] = &q;
    }
    if (!bucket[0] || !bucket[1] || !bucket[2] || !bucket[3]) return -1.0;
    const std::complex<double> b(unit_electrons(*bucket[0]) - unit_electrons(*bucket[2]),
                                 unit_electrons(*bucket[3]) - unit_electrons(*bucket[1]));
    return std::abs(b) / m.spec.conversion_gain_e_per_dn;
  };
  const double low = four_bucket_gain(0);
  if (low >= 0) return low;
  const QuadDrive* constant = nullptr;
  const QuadDrive* off = nullptr;
  for (const QuadDrive& q : quads) {
    if (q.sensor.frequency_index != 0) continue;
    if (q.lights[own].on && q.lights[own].amplitude > 0 && q.lights[own].frequency_hz <= 0) {
      if (!constant) constant = &q;
    } else if (!q.lights[own].on || q.lights[own].amplitude <= 0) {
      if (!off) off = &q;
    }
  }
  if (constant && off)
    return (unit_electrons(*constant) - unit_electrons(*off)) / m.spec.conversion_gain_e_per_dn;
  const double first = four_bucket_gain(1);  // ZerothMoment::estimated: the b_1 quads' scale
  return first >= 0 ? first : 0.0;
}

void SensorModel::set_incremental_precompute(bool enabled) {
  Impl& m = *impl_;
  m.incremental = enabled;
  if (!enabled) {
    m.static_fields = {};
    m.previous_returns = {};
    m.previous_return_begin = {};
    m.previous_bins = {};
    m.previous_bin_lights = {};
  }
}

bool SensorModel::incremental_precompute() const noexcept {
  return impl_->incremental;
}

std::size_t SensorModel::last_precompute_pixel_evaluations() const noexcept {
  return impl_->last_recomputed_pixels;
}

void SensorModel::set_thread_count(unsigned threads) {
  require(threads >= 1 && threads <= 64, "sensor model thread count", "1..64", threads);
  impl_->pool.reset();
  if (threads > 1) impl_->pool = std::make_unique<SensorRowPool>(threads - 1);
}

unsigned SensorModel::thread_count() const noexcept {
  return impl_->pool ? impl_->pool->workers() + 1 : 1;
}

std::uint16_t SensorModel::saturation_level() const noexcept {
  return impl_->max_dn;
}
std::span<const float> SensorModel::fpn_delay_s() const noexcept {
  return impl_->delay_s;
}
std::span<const float> SensorModel::fpn_gain() const noexcept {
  return impl_->gain;
}

}  // namespace tofpipe::sim
