// range: turns calibrated MomentFrames into multipath-corrected RangeFrames and organised point
// clouds (issue 5 §2, docs/range.md). A thin shell over tofpipe::range::RangePipeline:
//   subscribes /tofpipe/<camera>/moments,
//   publishes  /tofpipe/<camera>/range (msgs::RangeFrame) and /tofpipe/<camera>/points
//              (msgs::PointCloud): loan both, process in place, publish.
// Parameters: camera, method (naive | two_frequency | two_dirac | mese | pisarenko | adaptive),
// threads, max_returns, fx/fy/cx/cy (0: from the scene file `scene`, the sim's convention),
// noise_sigma (adaptive / two_frequency), confidence, range_interval, queue_capacity.
// The pipeline is prepared on the first frame and again whenever width, height, m or the base
// frequency of the incoming frames change (setup path, logged). A bad parameter or scene exits 2.
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/point_cloud.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/range/range_pipeline.hpp"
#include "tofpipe/runtime/node.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/scene_lookup.hpp"

namespace {

namespace fs = std::filesystem;
using tofpipe::runtime::ConfigError;
using tofpipe::runtime::Node;

// Intrinsics from the scene's camera named `camera` (or its only camera), the sim's convention.
struct SceneCamera {
  tofpipe::range::Intrinsics intrinsics;
  std::uint32_t width = 0, height = 0;
  double fov_deg = 0;
};

SceneCamera scene_camera(const std::string& scene_param, const std::string& camera) {
  const std::string path = tofpipe::sim::resolve_source_path(scene_param, TOFPIPE_SOURCE_DIR);
  tofpipe::sim::Scene scene;
  try {
    scene = tofpipe::sim::load_scene(path);
  } catch (const std::exception& e) {
    throw ConfigError(std::string("range: parameter scene: ") + e.what());
  }
  const auto index = tofpipe::sim::find_camera_or_only(scene, camera);
  if (!index)
    throw ConfigError("range: parameter camera: no camera '" + camera + "' in scene " + path);
  const tofpipe::sim::CameraSpec* spec = &scene.cameras[*index];
  SceneCamera out;
  out.width = spec->width;
  out.height = spec->height;
  out.fov_deg = spec->intrinsics.fov_deg;
  out.intrinsics =
      tofpipe::range::intrinsics_from_fov(spec->width, spec->height, spec->intrinsics.fov_deg);
  if (spec->intrinsics.fx > 0) out.intrinsics.fx = spec->intrinsics.fx;
  if (spec->intrinsics.fy > 0)
    out.intrinsics.fy = spec->intrinsics.fy;
  else if (spec->intrinsics.fx > 0)
    out.intrinsics.fy = spec->intrinsics.fx;
  if (spec->intrinsics.cx != 0 || spec->intrinsics.cy != 0) {
    out.intrinsics.cx = spec->intrinsics.cx;
    out.intrinsics.cy = spec->intrinsics.cy;
  }
  return out;
}

int run(Node& node) {
  // ---- setup: parameters ----
  const std::string camera = node.declare_string("camera", "camera0", "camera name (topics)");
  const std::string method_name =
      node.declare_string("method", "adaptive", "range method",
                          {"naive", "two_frequency", "two_dirac", "mese", "pisarenko", "adaptive"});
  const auto threads = node.declare<std::int64_t>("threads", 0, "", 0, 64,
                                                  "worker threads per frame (0: all cores)");
  const auto max_returns = node.declare<std::int64_t>("max_returns", 1, "", 1, 4,
                                                      "planes of returns_* in the RangeFrame");
  const double fx = node.declare<double>("fx", 0.0, "px", 0.0, 1e6, "focal length x (0: scene)");
  const double fy = node.declare<double>("fy", 0.0, "px", 0.0, 1e6, "focal length y (0: fx)");
  const double cx = node.declare<double>("cx", 0.0, "px", -1e6, 1e6, "principal point x");
  const double cy = node.declare<double>("cy", 0.0, "px", -1e6, 1e6, "principal point y");
  const std::string scene_param = node.declare_string(
      "scene", "", "scene file for the intrinsics when fx = 0 (the sim's scene)");
  const double noise_sigma = node.declare<double>(
      "noise_sigma", 5.0, "a.u.", 1e-6, 1e6,
      "noise per real component of a calibrated moment (adaptive / two_frequency; docs/range.md)");
  const auto max_sparse = node.declare<std::int64_t>(
      "adaptive_max_sparse_returns", 0, "", 0, 8,
      "adaptive: sparse fits of more returns go to the MESE (0: max(1, m - 2); 1 at m = 4 is "
      "MESE-like accuracy at ~1/14 of the CPU, docs/range.md)");
  const bool confidence = node.declare_bool("confidence", true, "Karlsson-Georgiou confidence");
  const bool range_interval =
      node.declare_bool("range_interval", false, "range_lower_m / range_upper_m from the bounds");
  const auto queue = node.declare<std::uint64_t>("queue_capacity", 2, "frames", 1, 64,
                                                 "moment frames queued before the oldest drops");

  tofpipe::range::RangeConfig config;
  config.method = *tofpipe::core::method_from_string(method_name);  // choices checked it
  config.threads = std::uint32_t(threads);
  config.max_returns = std::uint32_t(max_returns);
  config.adaptive_max_sparse_returns = std::uint32_t(max_sparse);
  config.compute_confidence = confidence;
  config.compute_range_interval = range_interval;
  config.solver.noise_sigma = noise_sigma;
  if (fx > 0) {
    config.intrinsics = {fx, fy > 0 ? fy : fx, cx, cy};
  } else if (!scene_param.empty()) {
    const SceneCamera sc = scene_camera(scene_param, camera);
    config.intrinsics = sc.intrinsics;
    node.log().info(
        "intrinsics from scene {} ({}x{}, fov {} deg): fx {:.3f} fy {:.3f} cx {:.2f} "
        "cy {:.2f}",
        scene_param, sc.width, sc.height, sc.fov_deg, config.intrinsics.fx, config.intrinsics.fy,
        config.intrinsics.cx, config.intrinsics.cy);
  } else {
    throw ConfigError("range: set fx (and fy, cx, cy) or scene (parameters fx = 0, scene empty)");
  }
  // cx = cy = 0 with explicit fx: keep them (a principal point in the corner is legal).

  // ---- setup: topics ----
  const std::string prefix = "/tofpipe/" + camera;
  auto moments_in =
      node.subscribe<tofpipe::msgs::MomentFrame>(prefix + "/moments", {.queue_capacity = queue});
  auto range_out = node.advertise<tofpipe::msgs::RangeFrame>(prefix + "/range");
  auto points_out = node.advertise<tofpipe::msgs::PointCloud>(prefix + "/points");

  tofpipe::range::RangePipeline pipeline;
  std::uint64_t processed = 0, loan_failures = 0;
  node.on_status([&](const tofpipe::msgs::NodeStatus&) {
    const auto& s = pipeline.last_statistics();
    node.log().info("{} frames ({}), last frame: {} valid points, {} saturated, {} no_signal",
                    processed, method_name, s.valid_points,
                    s.status_counts[std::size_t(tofpipe::core::PixelStatus::saturated)],
                    s.status_counts[std::size_t(tofpipe::core::PixelStatus::no_signal)]);
  });

  // ---- run ----
  return node.spin(
      moments_in, [&](const tofpipe::transport::Sample<tofpipe::msgs::MomentFrame>& sample) {
        const tofpipe::msgs::MomentFrame& in = sample.get();
        if (!pipeline.matches(in)) {
          // Setup path: a new size, order or frequency (first frame, or a capture plan change).
          try {
            pipeline.prepare(config, in.width, in.height, in.m, in.base_frequency_hz);
          } catch (const std::invalid_argument& e) {
            node.set_message(std::string("cannot range this frame: ") + e.what());
            node.log().error("cannot range frame {}: {}", in.header.sequence, e.what());
            return;
          }
          node.log().info("prepared {} for {}x{} m = {} at {:.4g} MHz, {} threads", method_name,
                          in.width, in.height, in.m, in.base_frequency_hz * 1e-6,
                          pipeline.thread_count());
        }
        auto range = range_out.loan();
        auto points = points_out.loan();
        if (!range || !points) {
          ++loan_failures;
          node.set_message("loan failed (" + std::to_string(loan_failures) + " frames dropped)");
          return;
        }
        pipeline.process(in, *range.value(), &*points.value());
        range_out.publish(std::move(range.value()));
        points_out.publish(std::move(points.value()));
        ++processed;
      });
}

}  // namespace

int main(int argc, char** argv) {
  return tofpipe::runtime::node_main("range", argc, argv, run);
}
