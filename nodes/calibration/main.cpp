// calibration: RawFrames in, calibrated MomentFrames out (issue 5; the math is
// tofpipe::calibration, docs/calibration.md; the node in docs/pipeline.md).
//
//   tofpipe launch launch/sim.yaml            (sim → calibration → range → outputs)
//   tofpipe_node_calibration -p camera:=tof0 -p table:=build-run/calibration/mirror_wall.exr
//
// Subscribes /tofpipe/<camera>/raw, publishes /tofpipe/<camera>/moments. Per RawFrame (one take):
// CalibrationPipeline::push (demodulation per the frame's quads, outlier-take rejection and
// averaging of `takes` takes, division by the table, optional Gaussian smoothing, b_0 measured or
// estimated, validity check and biasing, per-pixel status) into a loaned MomentFrame, published
// in place. The pipeline is prepared from the first RawFrame's quads and size and the table; a
// table that does not fit them (size, m, frequencies, b_0 mode, phase scheme) is a configuration
// error: its message, exit 2. A plan change upstream (other quads) re-prepares the same way.
// Header: the newest take's stamp_capture_ns (latency is end to end from that raw frame, ground
// truth matches by it), sensor_id / capture_plan_id / frame_id of the takes, and this node's own
// sequence (+1 per published frame).
// No signal: a pixel whose measured |b_0| is below no_signal_sigmas × its own noise σ(b_0) (from
// its buckets through the sensor noise model conversion_gain_e_per_dn, read_noise_electrons,
// black_level_dn; docs/calibration.md "No signal") or at most min_signal is flagged no_signal.
// The sensor values default to sim::SensorSpec's; with `scene` set they are the scene camera's
// (the camera named `camera`, or the scene's only one) and the three parameters must be left out.
#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

#include "tofpipe/calibration/calibration_pipeline.hpp"
#include "tofpipe/calibration/calibration_table.hpp"
#include "tofpipe/calibration/calibration_table_io.hpp"
#include "tofpipe/calibration/moment_plan.hpp"
#include "tofpipe/core/status.hpp"
#include "tofpipe/core/toeplitz.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/runtime/node.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/scene_lookup.hpp"

namespace {

namespace fs = std::filesystem;
namespace cal = tofpipe::calibration;
using tofpipe::core::PixelStatus;
using tofpipe::runtime::ConfigError;
using tofpipe::runtime::Node;

void check_topic_segment(const std::string& camera) {
  bool ok = !camera.empty();
  for (const char c : camera) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_') ok = false;
  }
  if (!ok) {
    throw ConfigError("calibration: parameter camera = '" + camera +
                      "' cannot be a topic segment (use [A-Za-z0-9_])");
  }
}

/// The table file, read and validated at start-up (size and plan are checked at the first frame).
cal::CalibrationTable load_table(const std::string& given_path) {
  // "launch/../build-run/x.exr" (a launch file's $(dirname)) reads better as "build-run/x.exr".
  const std::string path = fs::path(given_path).lexically_normal().string();
  if (!fs::exists(path)) {
    throw ConfigError("calibration: parameter table: calibration table '" + path +
                      "' does not exist; record it with `tofpipe calibrate --scene <the sim's "
                      "scene> --out " +
                      path + "` (or run with uncalibrated:=true and an empty table)");
  }
  cal::CalibrationTable table;
  try {
    table = cal::read_calibration_table(path);
  } catch (const std::exception& e) {
    throw ConfigError(std::string("calibration: parameter table: ") + e.what());
  }
  const cal::TableReport report = table.validate();
  if (!report.ok) {
    throw ConfigError("calibration: parameter table: calibration table '" + path +
                      "': " + report.summary());
  }
  return table;
}

/// The sensor of the scene's camera named `camera` (or its only camera).
tofpipe::sim::SensorSpec scene_sensor(const std::string& scene_param, const std::string& camera) {
  const std::string path = tofpipe::sim::resolve_source_path(scene_param, TOFPIPE_SOURCE_DIR);
  tofpipe::sim::Scene scene;
  try {
    scene = tofpipe::sim::load_scene(path);
  } catch (const std::exception& e) {
    throw ConfigError(std::string("calibration: parameter scene: ") + e.what());
  }
  const auto index = tofpipe::sim::find_camera_or_only(scene, camera);
  if (!index)
    throw ConfigError("calibration: parameter camera: no camera '" + camera + "' in scene " + path);
  return scene.cameras[*index].sensor;
}

/// c_j = 1 for every pixel and moment: moments pass uncalibrated (uncalibrated:=true).
cal::CalibrationTable identity_table(const cal::MomentPlan& plan) {
  cal::CalibrationTable table;
  table.allocate_for(plan);
  std::fill(table.c_re.begin(), table.c_re.end(), 1.0f);
  table.takes = 1;
  table.source = "<identity: uncalibrated>";
  return table;
}

int run(Node& node) {
  // ---- setup: parameters ----
  const std::string camera = node.declare_string(
      "camera", "camera0", "camera name: subscribes /tofpipe/<camera>/raw, publishes .../moments");
  const std::string table_path = node.declare_string(
      "table", "", "calibration table EXR (tofpipe calibrate); empty needs uncalibrated:=true");
  const bool uncalibrated = node.declare_bool(
      "uncalibrated", false, "no per-pixel calibration (identity table); needs an empty table");
  const auto takes = node.declare<std::int64_t>(
      "takes", 1, "takes", 1, cal::kMaxTakes,
      "raw frames averaged into one output frame (outlier takes rejected first)");
  const double sigma = node.declare<double>("smoothing_sigma_px", 0.6, "px", 0.0, 16.0,
                                            "Gaussian smoothing sigma of the moments; 0 = off");
  const std::string b0 = node.declare_string(
      "b0", "measured", "b0 from the plan's zeroth-moment quads, or estimated (Sec. 4.3)",
      {"measured", "estimated"});
  const double bias_epsilon = node.declare<double>(
      "bias_epsilon", double(tofpipe::core::kDefaultRelativeBias), "", 1e-9, 0.5,
      "biasing epsilon relative to b0 (Sec. 4.3: lambda_min >= epsilon * b0)");
  const bool bias = node.declare_bool(
      "bias", true, "bias indefinite pixels (false: mark them invalid_measurement)");
  const double min_signal =
      node.declare<double>("min_signal", 1.0, "DN", 0.0, 1e9, "b0 at or below this is no_signal");
  const double no_signal_sigmas = node.declare<double>(
      "no_signal_sigmas", 5.0, "sigma", 0.0, 100.0,
      "measured |b0| below this many of its own noise sigmas is no_signal; 0 = off");
  const double gain = node.declare<double>("conversion_gain_e_per_dn", 5.0, "e/DN", 1e-6, 1e6,
                                           "sensor conversion gain (noise model of sigma(b0))");
  const double read_noise = node.declare<double>("read_noise_electrons", 6.0, "e", 0.0, 1e6,
                                                 "sensor read noise RMS (noise model)");
  const double black = node.declare<double>("black_level_dn", 64.0, "DN", 0.0, 65535.0,
                                            "ADC offset of the raw buckets (noise model)");
  const std::string scene_param = node.declare_string(
      "scene", "", "scene file: the sensor noise model from its camera (empty: the parameters)");
  const double outlier_threshold = node.declare<double>(
      "outlier_threshold", 3.0, "", 1.0, 100.0, "kappa of the outlier-take rule (take_averager)");
  const auto m = node.declare<std::int64_t>("m", 0, "harmonics", 0, 8,
                                            "harmonics output; 0 = all the plan measures");
  const auto threads = node.declare<std::int64_t>(
      "threads", 2, "threads", 1, cal::kMaxThreads,
      "threads of the per-pixel work (row bands of every step, same output for any value): "
      "latency on 2 cores");
  const auto queue = node.declare<std::uint64_t>("queue_capacity", 2, "frames", 1, 8,
                                                 "raw frames queued before the oldest is dropped");
  const double log_interval_s = node.declare<double>(
      "log_interval_s", 5.0, "s", 0.0, 3600.0, "log the frame statistics this often; 0 = never");
  check_topic_segment(camera);
  if (node.options().list_params) node.start();  // prints the declarations and exits
  if (table_path.empty() && !uncalibrated) {
    throw ConfigError(
        "calibration: parameter table is empty: give the calibration table (record it with "
        "`tofpipe calibrate --scene <scene> --out <table.exr>`) or set uncalibrated:=true");
  }
  if (!table_path.empty() && uncalibrated) {
    throw ConfigError("calibration: parameters table = '" + table_path +
                      "' and uncalibrated = true contradict each other: give one");
  }
  cal::CalibrationConfig config;
  config.m = static_cast<std::uint32_t>(m);
  config.b0 = b0 == "estimated" ? cal::B0Mode::estimated : cal::B0Mode::measured;
  config.takes = static_cast<std::uint32_t>(takes);
  config.averaging.outlier_threshold = static_cast<float>(outlier_threshold);
  config.smoothing_sigma_px = static_cast<float>(sigma);
  config.apply_bias = bias;
  config.relative_bias = static_cast<float>(bias_epsilon);
  config.min_b0_signal = static_cast<float>(min_signal);
  config.no_signal_sigmas = static_cast<float>(no_signal_sigmas);
  config.conversion_gain_e_per_dn = static_cast<float>(gain);
  config.read_noise_electrons = static_cast<float>(read_noise);
  config.black_level_dn = static_cast<float>(black);
  if (!scene_param.empty()) {
    if (gain != 5.0 || read_noise != 6.0 || black != 64.0)
      throw ConfigError(
          "calibration: parameter scene = '" + scene_param +
          "' gives the sensor noise model: leave conversion_gain_e_per_dn, read_noise_electrons "
          "and black_level_dn out (or scene empty)");
    const tofpipe::sim::SensorSpec sensor = scene_sensor(scene_param, camera);
    config.conversion_gain_e_per_dn = static_cast<float>(sensor.conversion_gain_e_per_dn);
    config.read_noise_electrons = static_cast<float>(sensor.read_noise_electrons);
    config.black_level_dn = static_cast<float>(sensor.black_level_dn);
  }
  node.log().info(
      "no signal: |b0| < {} sigma(b0) or b0 <= {} DN; sensor {} e/DN, read noise {} e, black {} DN",
      config.no_signal_sigmas, config.min_b0_signal, config.conversion_gain_e_per_dn,
      config.read_noise_electrons, config.black_level_dn);
  config.threads = static_cast<std::uint32_t>(threads);

  // ---- setup: topics (under --check-params this is where the node stops) ----
  const std::string prefix = "/tofpipe/" + camera;
  auto raw_in = node.subscribe<tofpipe::msgs::RawFrame>(prefix + "/raw", {.queue_capacity = queue});
  auto moments_out = node.advertise<tofpipe::msgs::MomentFrame>(prefix + "/moments");

  // ---- setup: the table (size and plan are checked against the first frame) ----
  cal::CalibrationTable table;
  if (!uncalibrated) {
    table = load_table(table_path);
    node.log().info("table '{}': {}x{}, m = {} at {} Hz, b0 {}, L_cal {} m, {} takes", table_path,
                    table.width, table.height, table.m, table.base_frequency_hz,
                    cal::to_string(table.zeroth), table.calibration_path_m, table.takes);
  } else {
    node.log().warn("uncalibrated: no per-pixel calibration (identity table)");
  }
  // Where a frame goes when no loan is available: the takes stay in step, the frame is dropped.
  auto scratch = std::make_unique<tofpipe::msgs::MomentFrame>();

  cal::CalibrationPipeline pipeline;
  bool prepared = false;
  auto prepare = [&](const tofpipe::msgs::RawFrame& raw) {
    const std::span<const tofpipe::msgs::QuadSettings> quads(raw.quads.data(), raw.quad_count);
    try {
      cal::CalibrationTable t =
          uncalibrated ? identity_table(cal::analyse_plan(quads, raw.width, raw.height)) : table;
      pipeline.prepare(config, std::move(t), quads, raw.width, raw.height);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("calibration: frame ") + std::to_string(raw.header.sequence) +
                        " of " + raw_in.topic() + " (" + std::to_string(raw.width) + "x" +
                        std::to_string(raw.height) + ", " + std::to_string(raw.quad_count) +
                        " quads): " + e.what());
    }
    const cal::MomentPlan& plan = pipeline.plan();
    node.log().info(
        "{} from frame {}: {}x{}, {} quads, m = {} (output {}) at {} Hz, b0 {} ({}), {} take(s) "
        "per frame, smoothing sigma {} px, bias {}",
        prepared ? "plan changed: re-prepared" : "prepared", raw.header.sequence, plan.width,
        plan.height, plan.quads.size(), plan.m, pipeline.output_order(), plan.base_frequency_hz,
        cal::to_string(plan.zeroth), b0, config.takes, config.smoothing_sigma_px,
        config.apply_bias ? "on" : "off");
    prepared = true;
  };

  // ---- statistics, logged every log_interval_s ----
  std::uint64_t sequence = 0;
  std::uint64_t frames_window = 0, rejected_takes = 0, no_loan = 0;
  std::array<std::uint64_t, 11> status_window{};
  auto next_log = std::chrono::steady_clock::now();
  node.on_status([&](const tofpipe::msgs::NodeStatus&) {
    if (log_interval_s <= 0 || std::chrono::steady_clock::now() < next_log) return;
    next_log = std::chrono::steady_clock::now() +
               std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                   std::chrono::duration<double>(log_interval_s));
    if (frames_window == 0) return;
    const double pixels = double(frames_window) * pipeline.plan().pixel_count();
    const auto share = [&](PixelStatus s) {
      return 100.0 * double(status_window[std::size_t(s)]) / pixels;
    };
    node.log().info(
        "{} frames published (total {}): ok {:.1f} %, biased {:.1f} %, saturated {:.2f} %, "
        "no_signal {:.2f} %, invalid {:.2f} %; {} outlier takes rejected, {} frames without loan",
        frames_window, sequence, share(PixelStatus::ok), share(PixelStatus::biased),
        share(PixelStatus::saturated), share(PixelStatus::no_signal),
        share(PixelStatus::invalid_measurement), rejected_takes, no_loan);
    frames_window = 0;
    status_window = {};
  });

  // ---- run: one take per RawFrame ----
  return node.spin(raw_in, [&](const tofpipe::transport::Sample<tofpipe::msgs::RawFrame>& sample) {
    const tofpipe::msgs::RawFrame& raw = sample.get();
    if (!prepared) prepare(raw);
    auto loan = moments_out.loan();
    tofpipe::msgs::MomentFrame& out = loan ? *loan.value() : *scratch;
    cal::PushResult result = pipeline.push(raw, out);
    if (result == cal::PushResult::plan_mismatch || result == cal::PushResult::size_mismatch) {
      prepare(raw);  // a new plan upstream: the takes collected so far are dropped
      result = pipeline.push(raw, out);
    }
    if (result != cal::PushResult::frame_ready) return;
    out.header.stamp_capture_ns = raw.header.stamp_capture_ns;  // the newest take's
    out.header.sequence = sequence++;
    const cal::FrameStatistics& statistics = pipeline.last_statistics();
    for (std::size_t s = 0; s < status_window.size(); ++s) {
      status_window[s] += statistics.status_counts[s];
    }
    rejected_takes += statistics.rejection.rejected_count;
    ++frames_window;
    if (loan) {
      moments_out.publish(std::move(loan.value()));
    } else {
      ++no_loan;  // counted by the runtime as a loan failure (a drop downstream)
    }
  });
}

}  // namespace

int main(int argc, char** argv) {
  return tofpipe::runtime::node_main("calibration", argc, argv, run);
}
