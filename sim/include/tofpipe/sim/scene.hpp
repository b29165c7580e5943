// The scene data model of the simulator: cameras (with their sensor and default capture), light
// sources, materials, objects with motion, an optional scattering medium or an external transient
// cube. Plain values, validated once by load_scene() (scene_loader.hpp); the renderer and the
// sensor model only read them.
//
// Frames and units. World coordinates are metres, right-handed, no preferred up axis. A camera's
// pose maps its REP-103 *optical* frame (z forward, x right, y down) into the world. Times are
// seconds since the scene's t = 0. Frequencies [Hz], angles [rad] unless the name says _deg.
// Photometric scale: a light of power P [a.u.] at distance d from a Lambertian point of albedo ρ,
// incidence cosine cos θ_i, gives the pixel that sees the point the weight
//    w = P · ρ/π · cos θ_i / d²          [a.u.]  (the sensor turns a.u. into electrons)
// independent of the camera distance (a pixel's footprint grows as d², its solid angle falls as
// 1/d²). Weights of mirrors multiply by the reflectance, of media by the phase function.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace tofpipe::sim {

/// Rigid pose: a point p_local maps to orientation * p_local + position in the parent (world).
struct Pose {
  glm::dvec3 position{0.0};                    ///< [m]
  glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  ///< unit quaternion (w, x, y, z)
};

/// Linear and rotational motion over time: at time t the object's pose is
///   R(t) = exp(angular_velocity · t) about pivot (world), then translated by velocity · t.
struct Motion {
  glm::dvec3 velocity_mps{0.0};            ///< (m/s), world frame
  glm::dvec3 angular_velocity_radps{0.0};  ///< (rad/s), axis · rate, world frame
  glm::dvec3 pivot{0.0};                   ///< [m] centre of rotation, world frame
  bool is_static() const noexcept;
};

/// Periodic waveform shapes, each normalised to the range [0, 1] over one period (a light that
/// is off at 0 and fully on at 1; a sensor gate that routes charge to the bucket at 1).
enum class WaveformShape : std::uint8_t { sine, square, triangle };

/// Modulation as a Fourier series up to `harmonics` (the band limit of the driver/sensor).
struct WaveformSpec {
  WaveformShape shape = WaveformShape::square;
  std::uint32_t harmonics = 15;  ///< highest harmonic kept (odd shapes only have odd ones) [1]
  double duty_cycle = 0.5;       ///< square only, (0, 1)
};

/// In-exposure phase switching that makes the effective modulation sinusoidal (seed 000 Sec. 4.1).
enum class PhaseScheme : std::uint8_t {
  single = 0,                 ///< one phase for the whole exposure
  harmonic_cancellation = 1,  ///< Payne et al. 2010: n shifts k·π/(n+1), time ∝ sin((k+1)π/(n+1))
  arccos = 2,                 ///< Eq. 3: n equal sub-exposures at arccos(1 − (2k+1)/n)
};

/// How b_0 is captured (issue 5's calibration node uses the same choice).
enum class ZerothMoment : std::uint8_t {
  low_frequency = 0,  ///< four buckets at `zeroth_frequency_hz` (seed 000 Sec. 6: 900 kHz)
  unmodulated = 1,    ///< one quad with constant light minus one quad with the light off
  estimated = 2,      ///< none captured (Sec. 4.3 estimates it)
};

/// The default capture a camera runs when no CapturePlan topic overrides it.
struct CaptureSpec {
  double base_frequency_hz = 23e6;  ///< f, harmonic j is captured at j·f [Hz]
  std::uint32_t order = 3;          ///< m, harmonics 1..m [1] (3 × 23 MHz ≤ light_max_hz)
  double exposure_s = 1e-3;         ///< per quad [s]
  double frame_rate_hz = 30.0;      ///< frames per second [Hz]
  PhaseScheme phase_scheme = PhaseScheme::arccos;
  std::uint32_t phase_steps = 8;  ///< n of the phase scheme [1]
  ZerothMoment zeroth_moment = ZerothMoment::low_frequency;
  double zeroth_frequency_hz = 0.9e6;  ///< for ZerothMoment::low_frequency [Hz]
  std::uint32_t takes = 1;             ///< takes (repeated frames) averaged downstream [1]
  /// Orthogonal heterodyne capture for Doppler (seed 002 Eqs. 6–8): 0 = none, else sensor =
  /// light + k/T with this k, captured as four extra quads at the base frequency.
  std::int32_t heterodyne_cycles = 0;
};

/// Sensor model parameters of one camera (defaults: an OPT8241-class 320×240 sensor).
struct SensorSpec {
  WaveformSpec light_waveform{};          ///< illumination modulation
  WaveformSpec sensor_waveform{};         ///< demodulation gate
  double electrons_per_unit_per_s = 4e7;  ///< photo-electrons per second per weight a.u. [e/s]
  double ambient_electrons_per_s = 2e5;   ///< ambient light per pixel [e/s]
  double full_well_electrons = 20000.0;   ///< saturation of one bucket [e]
  double conversion_gain_e_per_dn = 5.0;  ///< [e/DN]
  double read_noise_electrons = 6.0;      ///< RMS [e]
  double black_level_dn = 64.0;           ///< ADC offset [DN]
  std::uint32_t adc_bits = 12;            ///< ADC resolution [bit], ≤ 16
  bool shot_noise = true;                 ///< Poisson photon noise on/off (off: exact means)
  double fpn_phase_rad = 0.05;            ///< per-pixel phase offset, RMS [rad]
  double fpn_amplitude = 0.03;            ///< per-pixel relative gain, RMS [1]
  double fpn_correlation_px = 8.0;        ///< spatial smoothness of the offsets [px]
  double thermal_drift_rad_per_s = 0.0;   ///< phase drift of the modulation chain [rad/s]
  double thermal_drift_tau_s = 300.0;     ///< warm-up time constant: drift saturates [s]
  double outlier_probability = 0.0;       ///< share of takes with a synchronisation glitch [1]
  double clock_offset_ppm = 0.0;          ///< this device's oscillator error [ppm] (beats)
  /// Identity of the device's fixed pattern; 0 = derived from sensor_id. The FPN maps depend on
  /// it alone (not on render.seed, which only drives noise), so a calibration table recorded
  /// with one noise seed still matches the same device under another.
  std::uint64_t fpn_seed = 0;
};

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< [px]; 0 = derived from fov_deg
  double fov_deg = 60.0;                  ///< horizontal field of view when fx is 0 [deg]
};

struct ModulationLimits {
  double light_min_hz = 12e6;   ///< lowest modulated light frequency (b_0 quads exempt) [Hz]
  double light_max_hz = 80e6;   ///< [Hz]
  double sensor_max_hz = 95e6;  ///< [Hz]
};

struct CameraSpec {
  std::string name;
  std::uint32_t sensor_id = 0;  ///< device index in CapturePlans / Header.sensor_id
  std::uint32_t width = 320;    ///< [px]
  std::uint32_t height = 240;   ///< [px]
  Intrinsics intrinsics{};
  Pose pose{};      ///< world <- camera optical frame
  Motion motion{};  ///< (a moving camera; usually static)
  ModulationLimits limits{};
  SensorSpec sensor{};
  CaptureSpec capture{};
};

struct LightSpec {
  std::string name;
  /// Index into Scene::cameras whose capture modulates this light (its "device"), or -1 for a
  /// light that is always on, unmodulated (an ambient lamp; adds to the ambient of every quad).
  std::int32_t device = 0;
  bool colocated = true;              ///< at the device camera's optical centre (pose ignored)
  Pose pose{};                        ///< world <- light frame (z = beam axis) when not colocated
  double power = 1.0;                 ///< radiant intensity on axis [a.u./sr]
  double beam_half_angle_deg = 90.0;  ///< cone; outside it no light [deg]
};

/// Subsurface / volumetric response of a surface as an exponentially modified Gaussian in path
/// length (seed 000 Fig. 11b; Heide et al. 2014): Gaussian (σ) convolved with an exponential of
/// mean `decay_m`, total weight = the surface's albedo weight.
struct SubsurfaceSpec {
  double sigma_m = 0.0;  ///< Gaussian width in optical path length [m]
  double decay_m = 0.0;  ///< exponential mean extra path length [m]; 0 = pure Gaussian
};

enum class MaterialKind : std::uint8_t { lambertian, mirror };

struct MaterialSpec {
  std::string name;
  MaterialKind kind = MaterialKind::lambertian;
  double albedo = 0.8;                       ///< Lambertian reflectance [0, 1]
  double reflectance = 0.9;                  ///< mirror reflectance [0, 1]
  double roughness_rad = 0.0;                ///< glossy mirror lobe width; 0 = perfect mirror [rad]
  std::optional<SubsurfaceSpec> subsurface;  ///< Lambertian only
};

enum class ShapeKind : std::uint8_t { plane, rectangle, box, sphere };

/// Shapes in their local frame: plane z = 0 with normal +z (infinite); rectangle z = 0,
/// |x| ≤ size.x/2, |y| ≤ size.y/2, normal +z (one-sided for mirrors, two-sided for diffuse);
/// box centred, edges size; sphere centred, radius.
struct ObjectSpec {
  std::string name;
  ShapeKind shape = ShapeKind::plane;
  Pose pose{};                 ///< world <- local at t = 0
  glm::dvec3 size{1.0};        ///< rectangle: x, y; box: x, y, z [m]
  double radius = 0.5;         ///< sphere [m]
  std::uint32_t material = 0;  ///< index into Scene::materials
  Motion motion{};
};

/// Homogeneous medium filling the scene (fog, seed 002 Fig. 12): single scattering with a
/// Henyey–Greenstein phase function, attenuation exp(−(σ_s + σ_a)·length) on every path.
struct MediumSpec {
  double scattering_per_m = 0.0;  ///< σ_s [1/m]
  double absorption_per_m = 0.0;  ///< σ_a [1/m]
  double anisotropy = 0.0;        ///< Henyey–Greenstein g ∈ (−1, 1)
};

enum class CubeFormat : std::uint8_t { npy, exr };

/// An external transient cube replaces geometry for one camera: per pixel, the impulse response
/// over optical path length in bins of `bin_width_m` starting at `start_m`.
struct TransientCubeSpec {
  std::string path;  ///< resolved against the scene file's folder
  CubeFormat format = CubeFormat::npy;
  double bin_width_m = 0.01;  ///< [m] optical path length per bin
  double start_m = 0.0;       ///< optical path length of bin 0's start [m]
  double scale = 1.0;         ///< multiplies every value into weight a.u. [1]
  std::uint32_t camera = 0;   ///< index into Scene::cameras
};

/// A synthetic return every pixel of camera 0 sees (single-pixel studies, seed 000 Fig. 11): with
/// any of these the scene needs no geometry; light 0 is the source.
struct SyntheticReturnSpec {
  double path_length_m = 0;  ///< optical path length [m]
  double weight = 1;         ///< [a.u.]
  double sigma_m = 0;        ///< EMG Gaussian width [m]; 0 and decay 0 = Dirac
  double decay_m = 0;        ///< EMG exponential mean [m]
};

struct RenderSpec {
  std::uint32_t max_bounces = 1;        ///< diffuse interreflection bounces (0 = direct only)
  double indirect_noise_target = 0.01;  ///< relative RMS of the indirect estimate per pixel [1]
  std::uint32_t max_samples = 4096;     ///< per pixel cap on indirect samples
  double bin_width_m = 0.02;            ///< path-length bins of continuous parts [m]
  std::uint64_t seed = 1;               ///< everything random derives from it
};

struct Scene {
  std::string name;
  std::string source_path;  ///< the YAML file it came from ("" if built in code)
  std::string description;
  double duration_s = 0.0;  ///< loop length; 0 = static (loop any time) [s]
  std::vector<CameraSpec> cameras;
  std::vector<LightSpec> lights;
  std::vector<MaterialSpec> materials;
  std::vector<ObjectSpec> objects;
  std::optional<MediumSpec> medium;
  std::optional<TransientCubeSpec> transient_cube;
  std::vector<SyntheticReturnSpec> synthetic_returns;
  RenderSpec render{};
  /// True if nothing moves: geometry, cameras, and lights are static (render once, re-noise).
  bool is_static() const noexcept;
};

}  // namespace tofpipe::sim
