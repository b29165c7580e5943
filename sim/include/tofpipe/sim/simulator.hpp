// One camera's simulation loop, shared by the sim node and `tofpipe sim render`: render the scene
// (once if static, per frame if anything moves), precompute the sensor's expected signal, then
// per frame re-noise and fill a RawFrame and its GroundTruth. Deterministic for the scene seed.
//
// Times. Frame i starts at t_i = i·frame_period_s (unwrapped): the quads' exposure start times,
// thermal drift and the beats with other devices run on t_i. The geometry is rendered at the
// scene time t_i wrapped into [0, duration_s) when looping (duration_s > 0), so a loop repeats
// the same ground truth while the noise, drift and beats go on.
// Ground truth (msgs/GroundTruth.msg) counts only the lights this camera drives (its own
// device's): direct = Σ weights of its direct returns, indirect = Σ weights of its mirror and
// interreflection returns + its continuous bins, both × SensorModel::zeroth_moment_gain [b_0
// units]; returns = its analytic returns, the strongest Limits.MAX_RETURNS by weight ordered by
// path length, range = path length / 2 (a colocated light's range; for a separate light it is
// the range a ToF camera reports). External cubes take direct/indirect from the renderer.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "tofpipe/msgs/capture_plan.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/sim/renderer.hpp"
#include "tofpipe/sim/scene.hpp"
#include "tofpipe/sim/sensor_model.hpp"
#include "tofpipe/sim/transient.hpp"

namespace tofpipe::sim {

struct SimulatorOptions {
  std::uint32_t camera = 0;  ///< index into Scene::cameras
  bool loop = true;          ///< wrap scene time at Scene::duration_s
};

class Simulator {
 public:
  /// Validates, builds the renderer and sensor model and the scene's default plan. Throws.
  Simulator(const Scene& scene, SimulatorOptions options);
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;

  /// Replaces the plan (from the CapturePlan topic). Returns "" or why it was rejected; the old
  /// plan stays in force on rejection. Re-precomputes at the next frame.
  std::string set_plan(const msgs::CapturePlan& plan);
  const msgs::CapturePlan& plan() const noexcept;

  /// Renders whatever is static now (the long pre-render), reporting progress.
  void prepare(const ProgressCallback& progress = {});
  /// prepare() without rendering: takes the render of `prepared`, a prepared Simulator of the same
  /// scene and camera (the sim node's second worker). Throws std::invalid_argument otherwise.
  void prepare_from(const Simulator& prepared);

  /// Frame `index` of the loop: fills raw (header.sequence = index, stamps left to the caller
  /// except stamp_capture_ns when capture_stamp_ns ≠ 0) and truth. Allocation-free for static
  /// scenes once prepared.
  void frame(std::uint64_t index, msgs::RawFrame& raw, msgs::GroundTruth& truth,
             std::uint64_t capture_stamp_ns = 0);

  /// Sets the capture stamps of a frame this Simulator filled: header.stamp_capture_ns (raw and
  /// truth) = capture_stamp_ns, the mid-exposure of the first quad, and each quad's
  /// stamp_exposure_start_ns from its exposure slot (a pipelined node stamps at publish time).
  void stamp(msgs::RawFrame& raw, msgs::GroundTruth& truth,
             std::uint64_t capture_stamp_ns) const noexcept;

  double frame_period_s() const noexcept;
  const Scene& scene() const noexcept;
  std::uint32_t camera() const noexcept;
  const CameraSpec& camera_spec() const noexcept;

  /// Scene time [s] the geometry of frame `index` is rendered at (wrapped when looping).
  double scene_time_s(std::uint64_t index) const noexcept;
  /// Quads of this camera in frame `index` of the plan (RawFrame::quad_count).
  std::uint32_t quad_count(std::uint64_t index = 0) const noexcept;
  /// The transient the last frame (or prepare) used (`tofpipe sim render --transient`).
  const TransientImage& transient() const noexcept;
  /// What the sensor model decided in the last frame (outlier, drift, saturated pixels).
  const ExposureInfo& last_exposure() const noexcept;
  const RenderStatistics& render_statistics() const noexcept;
  /// [DN per a.u.] the ground truth scale (SensorModel::zeroth_moment_gain of the plan's quads).
  double zeroth_moment_gain() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tofpipe::sim
