#include "tofpipe/calibration/sim_setup.hpp"

#include <memory>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/simulator.hpp"

namespace tofpipe::calibration {

sim::Scene make_calibration_setup(const sim::Scene& target, std::uint32_t camera,
                                  const sim::Scene& setup) {
  if (camera >= target.cameras.size()) {
    throw std::invalid_argument(fmt::format("camera index {} but scene '{}' has {} camera(s)",
                                            camera, target.name, target.cameras.size()));
  }
  const std::string where = setup.source_path.empty() ? setup.name : setup.source_path;
  if (setup.synthetic_returns.size() != 1) {
    throw std::invalid_argument(fmt::format(
        "{}: synthetic_returns: a calibration setup shows every pixel exactly one Dirac (seed 000 "
        "Sec. 4.2), this one has {} synthetic returns",
        where, setup.synthetic_returns.size()));
  }
  const sim::SyntheticReturnSpec& dirac = setup.synthetic_returns.front();
  if (dirac.sigma_m != 0 || dirac.decay_m != 0) {
    throw std::invalid_argument(fmt::format(
        "{}: synthetic_returns[0]: the calibration return must be a Dirac (sigma_m 0, decay_m 0), "
        "is sigma_m {} decay_m {}",
        where, dirac.sigma_m, dirac.decay_m));
  }
  if (setup.lights.empty()) {
    throw std::invalid_argument(where + ": lights: the calibration setup needs its light");
  }
  sim::Scene s = setup;
  s.name = setup.name + "_for_" + target.name;
  s.description = "calibration setup '" + setup.name + "' seen by camera '" +
                  target.cameras[camera].name + "' of scene '" + target.name + "'";
  s.duration_s = 0;
  s.cameras = {target.cameras[camera]};
  s.cameras[0].pose = {};    // synthetic returns ignore geometry; the setup does not move
  s.cameras[0].motion = {};  // (a moving target camera still has the same sensor)
  // The setup's lights are all driven by the one camera (its device), as in the setup file.
  for (auto& light : s.lights) {
    if (light.device >= 0) light.device = 0;
  }
  // Geometry-free: the synthetic Dirac is everything a pixel sees.
  s.objects.clear();
  s.materials.clear();
  s.medium.reset();
  s.transient_cube.reset();
  // The fixed pattern follows the device (SensorSpec::fpn_seed, else sensor_id), both copied with
  // the camera; the render seed only changes the noise of the takes.
  s.render.seed = target.render.seed;
  sim::validate_scene(s);
  return s;
}

SetupTakes render_setup_takes(const sim::Scene& setup, std::uint32_t takes,
                              std::uint64_t first_frame,
                              const std::function<void(std::uint32_t, std::uint32_t)>& progress) {
  if (setup.cameras.empty() || setup.synthetic_returns.empty())
    throw std::invalid_argument("calibration setup '" + setup.name +
                                "': needs a camera and its synthetic Dirac");
  const sim::CameraSpec& camera = setup.cameras[0];
  sim::Simulator simulator(setup, {.camera = 0, .loop = true});
  simulator.prepare();
  auto raw = std::make_unique<msgs::RawFrame>();
  auto truth = std::make_unique<msgs::GroundTruth>();
  MomentDemodulator demodulator;
  SetupTakes out;
  out.takes.resize(takes);
  out.calibration_path_m = setup.synthetic_returns[0].path_length_m;
  for (std::uint32_t t = 0; t < takes; ++t) {
    simulator.frame(first_frame + t, *raw, *truth);
    if (t == 0) demodulator.prepare(*raw);
    out.takes[t].allocate(camera.width, camera.height, demodulator.plan().m);
    if (demodulator.demodulate(*raw, out.takes[t]) != DemodulationResult::ok)
      throw std::runtime_error(
          fmt::format("calibration take {}: the frame does not match the first take's plan", t));
    if (progress) progress(t + 1, takes);
  }
  out.plan = demodulator.plan();
  return out;
}

}  // namespace tofpipe::calibration
