// One camera's simulation loop, shared by the sim node and `tofpipe sim render`: render the scene
// (once if static, per frame if anything moves), precompute the sensor's expected signal, then
// per frame re-noise and fill a RawFrame and its GroundTruth. Deterministic for the scene seed.
#pragma once

#include <cstdint>
#include <memory>

#include "tofpipe/msgs/capture_plan.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/sim/renderer.hpp"
#include "tofpipe/sim/scene.hpp"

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

  /// Frame `index` of the loop: fills raw (header.sequence = index, stamps left to the caller
  /// except stamp_capture_ns when capture_stamp_ns ≠ 0) and truth. Allocation-free for static
  /// scenes once prepared.
  void frame(std::uint64_t index, msgs::RawFrame& raw, msgs::GroundTruth& truth,
             std::uint64_t capture_stamp_ns = 0);

  double frame_period_s() const noexcept;
  const Scene& scene() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tofpipe::sim
