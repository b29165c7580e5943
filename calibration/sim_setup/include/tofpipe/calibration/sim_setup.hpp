// The calibration setup in the simulator (seed 000 Sec. 4.2 / Fig. 4: the light pointed at the
// sensor through a diffuser, one Dirac per pixel at a known path, sim/scenes/calibration.yaml)
// seen by THE SAME CAMERA as a target scene, and its takes rendered and demodulated. Setup-time
// code (allocates, throws); `tofpipe calibrate`, `tofpipe evaluate` and `tofpipe bench` record
// their tables through it.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "tofpipe/calibration/moment_demodulator.hpp"
#include "tofpipe/calibration/moment_plan.hpp"
#include "tofpipe/sim/scene.hpp"

namespace tofpipe::calibration {

/// Frame index of the first calibration take: the setup runs as a warmed-up sensor (frame 10^6,
/// 9.3 h at 30 fps: any thermal drift has saturated) and its noise streams are not those of the
/// live stream's first frames, which share (seed, camera, frame index).
inline constexpr std::uint64_t kFirstCalibrationFrame = 1'000'000;

/// The setup with camera `camera` of `target` in place of its own: sensor (fixed pattern:
/// SensorSpec::fpn_seed, else sensor_id), capture, resolution, limits, name, sensor id; static
/// pose. The setup's lights are driven by that camera; geometry, medium and transient cube go (the
/// synthetic Dirac is everything a pixel sees); the render seed is the target's. Throws
/// std::invalid_argument for a bad camera index or a setup that is not one Dirac with a light.
sim::Scene make_calibration_setup(const sim::Scene& target, std::uint32_t camera,
                                  const sim::Scene& setup);

/// Demodulated takes of a calibration setup, ready for CalibrationTable::record.
struct SetupTakes {
  MomentPlan plan;
  std::vector<DemodulatedFrame> takes;
  double calibration_path_m = 0;  ///< the Dirac's path length [m] (RecordOptions)
};

/// Renders frames first_frame .. first_frame + takes − 1 of `setup` (camera 0) and demodulates
/// them. `progress(done, total)` after each take. Throws std::invalid_argument when the simulator
/// refuses the setup, std::runtime_error when a take does not match the first take's plan.
SetupTakes render_setup_takes(
    const sim::Scene& setup, std::uint32_t takes,
    std::uint64_t first_frame = kFirstCalibrationFrame,
    const std::function<void(std::uint32_t, std::uint32_t)>& progress = {});

}  // namespace tofpipe::calibration
