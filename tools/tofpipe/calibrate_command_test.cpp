// `tofpipe calibrate` (calibrate_command.hpp): the calibration setup is seen by the target scene's
// own camera — same sensor, fixed pattern, capture plan, size and seed — and the command writes a
// table that fits the target camera's plan, or refuses.
#include "calibrate_command.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "tofpipe/calibration/calibration_table_io.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/sensor_model.hpp"

namespace tofpipe::cli {
namespace {

namespace fs = std::filesystem;

sim::Scene load(const std::string& relative) {
  return sim::load_scene(std::string(TOFPIPE_SOURCE_DIR) + "/" + relative);
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t pos = text.find(from); pos != std::string::npos;
       pos = text.find(from, pos + to.size()))
    text.replace(pos, from.size(), to);
  return text;
}

TEST(CalibrationSetup, IsSeenByTheTargetCameraWithItsSensorPlanSizeAndSeed) {
  sim::Scene target = load("sim/scenes/mirror_wall.yaml");
  auto& camera = target.cameras.at(0);
  camera.width = 40;
  camera.height = 30;
  camera.sensor.fpn_phase_rad = 0.08;
  camera.sensor.read_noise_electrons = 9;
  camera.capture.order = 3;
  camera.capture.base_frequency_hz = 16e6;
  target.render.seed = 77;
  const sim::Scene calibration = load("sim/scenes/calibration.yaml");

  const sim::Scene setup = make_calibration_setup(target, 0, calibration);
  ASSERT_EQ(setup.cameras.size(), 1U);
  const auto& c = setup.cameras[0];
  EXPECT_EQ(c.name, camera.name);
  EXPECT_EQ(c.width, 40U);
  EXPECT_EQ(c.height, 30U);
  EXPECT_EQ(c.sensor.fpn_phase_rad, 0.08);
  EXPECT_EQ(c.sensor.read_noise_electrons, 9);
  EXPECT_EQ(c.capture.order, 3U);
  EXPECT_EQ(c.capture.base_frequency_hz, 16e6);
  EXPECT_EQ(setup.render.seed, 77U);
  ASSERT_EQ(setup.synthetic_returns.size(), 1U);
  EXPECT_EQ(setup.synthetic_returns[0].path_length_m,
            calibration.synthetic_returns[0].path_length_m);
  EXPECT_TRUE(setup.objects.empty());
  ASSERT_FALSE(setup.lights.empty());
  EXPECT_EQ(setup.lights[0].device, 0);

  // The point of it: the sim draws the same fixed pattern for the setup as for the target.
  const sim::SensorModel in_setup(setup, 0), in_target(target, 0);
  ASSERT_EQ(in_setup.fpn_delay_s().size(), std::size_t(40) * 30);
  EXPECT_TRUE(std::equal(in_setup.fpn_delay_s().begin(), in_setup.fpn_delay_s().end(),
                         in_target.fpn_delay_s().begin()));
  EXPECT_TRUE(std::equal(in_setup.fpn_gain().begin(), in_setup.fpn_gain().end(),
                         in_target.fpn_gain().begin()));
  // The fixed pattern is the device's (SensorSpec::fpn_seed), not the noise seed's: another
  // render.seed keeps it, another device another one (the control).
  target.render.seed = 78;
  const sim::SensorModel reseeded(target, 0);
  EXPECT_TRUE(std::equal(in_setup.fpn_delay_s().begin(), in_setup.fpn_delay_s().end(),
                         reseeded.fpn_delay_s().begin()));
  target.cameras.at(0).sensor.fpn_seed = 78;
  const sim::SensorModel other(target, 0);
  EXPECT_FALSE(std::equal(in_setup.fpn_delay_s().begin(), in_setup.fpn_delay_s().end(),
                          other.fpn_delay_s().begin()));
}

TEST(CalibrationSetup, RefusesASetupThatIsNotOneDiracAndABadCameraIndex) {
  const sim::Scene target = load("sim/scenes/mirror_wall.yaml");
  sim::Scene two = load("sim/scenes/calibration.yaml");
  two.synthetic_returns.push_back({.path_length_m = 0.5, .weight = 0.1});
  EXPECT_THROW(make_calibration_setup(target, 0, two), std::invalid_argument);
  sim::Scene spread = load("sim/scenes/calibration.yaml");
  spread.synthetic_returns[0].sigma_m = 0.05;
  EXPECT_THROW(make_calibration_setup(target, 0, spread), std::invalid_argument);
  EXPECT_THROW(make_calibration_setup(target, 1, load("sim/scenes/calibration.yaml")),
               std::invalid_argument);
}

TEST(CalibrateCommand, WritesATableForThePlanOptionsAndRefusesAnotherwise) {
  const fs::path dir =
      fs::temp_directory_path() / ("calibrate_command_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path scene = dir / "wall.yaml";
  std::ofstream(scene) << replace_all(
      replace_all(read_text(std::string(TOFPIPE_SOURCE_DIR) + "/sim/scenes/mirror_wall.yaml"),
                  "width: 320", "width: 32"),
      "height: 240", "height: 24");

  CalibrateOptions options;
  options.scene = scene.string();
  options.out = (dir / "tables" / "m3.exr").string();  // folders are created
  options.takes = 6;
  options.order = 3;
  options.progress = false;
  std::ostringstream out, err;
  ASSERT_EQ(run_calibrate(options, out, err), runtime::kExitOk) << err.str();
  const auto table = calibration::load_calibration_table(options.out, 32, 24);
  EXPECT_EQ(table.m, 3U) << "the --order option reached the plan";
  EXPECT_EQ(table.takes, 6U);
  EXPECT_NE(out.str().find("c3 "), std::string::npos) << out.str();

  // An order the camera's limits forbid (m = 8 at 23 MHz: 184 MHz > 100 MHz): usage error.
  options.order = 8;
  options.out = (dir / "m8.exr").string();
  EXPECT_EQ(run_calibrate(options, out, err), runtime::kExitUsageError);
  EXPECT_FALSE(fs::exists(options.out));
  // Zero takes: usage error.
  options.order = -1;
  options.takes = 0;
  EXPECT_EQ(run_calibrate(options, out, err), runtime::kExitUsageError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tofpipe::cli
