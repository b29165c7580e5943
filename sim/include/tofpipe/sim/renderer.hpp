// Light transport for one camera of a scene: fills a TransientImage (transient.hpp) with
// everything the scene can create and nothing more (seed 000 Sec. 6 scenes, seed 002 Fig. 12):
//   * direct paths: light → first surface → camera (Lambertian: inverse square and cosine,
//     scene.hpp's photometric scale; subsurface materials give an EMG instead of a Dirac);
//   * specular paths through planar mirrors, exact by the image method (mirror the light source
//     in each mirror plane, up to two mirror reflections; visibility checked on every segment);
//     glossy mirrors spread the image return into a Gaussian in path length;
//   * diffuse interreflection (max_bounces ≥ 1): light → surface A → surface B → camera, binned,
//     with the number of samples per pixel chosen to meet RenderSpec::indirect_noise_target;
//   * single scattering in a homogeneous medium (fog), binned;
//   * an external transient cube instead of geometry (transient_cube.hpp).
// Path types nothing in the scene can create are skipped (no mirrors → no image method, albedo 0
// or max_bounces 0 → no interreflection, no medium → no fog).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include "tofpipe/sim/scene.hpp"
#include "tofpipe/sim/transient.hpp"

namespace tofpipe::sim {

/// Fog single scattering starts this far from the camera [m]: a light at the camera makes the
/// integrand ∝ 1/t² there (a real sensor's near field is out of focus and outside the beam).
inline constexpr double kFogNearClipM = 0.1;

/// Called with done/total work units during long renders (the node's progress bar).
using ProgressCallback = std::function<void(std::uint64_t done, std::uint64_t total)>;

struct RenderStatistics {
  std::uint64_t direct_returns = 0;
  std::uint64_t mirror_returns = 0;
  std::uint64_t indirect_samples = 0;  ///< diffuse interreflection samples, all pixels
  std::uint64_t medium_samples = 0;
  double seconds = 0;  ///< wall time of the last render() [s]
};

class Renderer {
 public:
  /// Checks what the renderer needs of the scene and camera (throws std::invalid_argument with
  /// the field and value) and precomputes static geometry. Loads the transient cube if any.
  Renderer(const Scene& scene, std::uint32_t camera);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// Renders the camera's transients and ground truth at scene time `time_s` [s] (objects at
  /// their moved poses; path rates from their velocities). Deterministic for the scene seed and
  /// time; bit-identical for any thread count. Setup-rate code (static scenes render once): it
  /// allocates per-row scratch and resizes `out` on every call. `progress` runs on the calling
  /// thread as rows finish (done rows, total rows; the last call has done = total).
  void render(double time_s, TransientImage& out, const ProgressCallback& progress = {});

  const RenderStatistics& statistics() const noexcept;

  /// Worker threads of render() (0 = std::thread::hardware_concurrency()). The result does not
  /// depend on it: every random number derives from (seed, camera, pixel).
  void set_thread_count(std::uint32_t threads) noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tofpipe::sim
