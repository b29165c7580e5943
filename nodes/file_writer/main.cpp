// file_writer: writes every n-th RangeFrame of /tofpipe/<camera>/range — and its PointCloud from
// /tofpipe/<camera>/points when a cloud format is asked for — as files in out_dir:
// <camera>_<sequence>_depth.exr, _depth.png, _amplitude.png, _points.pcd, _points.ply
// (docs/outputs.md).
//
//   tofpipe launch launch/sim.yaml out_dir:=/tmp/tof every_n:=10
//
// Setup: parameters, out_dir created and checked writable (a bad one: its error, exit 2, before
// any topic), buffers allocated, writer thread started. Run: each frame is copied into a free
// pre-allocated buffer and handed to the writer thread (outputs::FrameFileWriter); files are
// written off the receive path, and a frame that finds every buffer busy is dropped and counted.
#include <cctype>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "tofpipe/msgs/point_cloud.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/outputs/file_writer.hpp"
#include "tofpipe/runtime/clock.hpp"
#include "tofpipe/runtime/node.hpp"

namespace {

using tofpipe::runtime::ConfigError;
using tofpipe::runtime::Node;

void check_topic_segment(const std::string& camera) {
  if (camera.empty()) throw ConfigError("file_writer: parameter camera: empty");
  for (const char c : camera) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_') {
      throw ConfigError("file_writer: parameter camera: '" + camera +
                        "' cannot be a topic segment (use [A-Za-z0-9_])");
    }
  }
}

int run(Node& node) {
  // ---- setup: parameters ----
  const std::string camera = node.declare_string(
      "camera", "camera0", "camera name: topics /tofpipe/<camera>/range and /points, file prefix");
  const std::string out_dir =
      node.declare_string("out_dir", "tofpipe_output", "directory for the files (created)");
  const auto every_n = node.declare<std::uint64_t>(
      "every_n", 30, "frames", 1, 1'000'000, "write range frames 0, n, 2n, ... of those received");
  const std::string formats_param =
      node.declare_string("formats", "exr,png,pcd", "comma list of exr, png, pcd, ply");
  const auto decimation = node.declare<std::uint64_t>("decimation", 2, "px", 1, 64,
                                                      "point clouds: every k-th pixel in x and y");
  const double depth_range_m = node.declare<double>(
      "depth_range_m", 0.0, "m", 0.0, 1e4,
      "depth PNG colour range [0, this]; 0 = auto (2nd-98th percentile of usable pixels)");
  const double amplitude_range =
      node.declare<double>("amplitude_range", 0.0, "a.u.", 0.0, 1e12,
                           "amplitude PNG colour range [0, this]; 0 = auto (2nd-98th percentile)");
  const auto queue_depth = node.declare<std::uint64_t>("queue_depth", 3, "frames", 1, 16,
                                                       "pre-allocated frame buffers (~28 MB each)");
  const double cloud_timeout_ms = node.declare<double>(
      "cloud_timeout_ms", 500.0, "ms", 1.0, 10000.0,
      "wait this long for a written frame's point cloud, then write it without");

  // ---- setup: the writer (before any topic: a bad out_dir exits 2 without RouDi) ----
  if (node.options().list_params) node.start();  // prints and exits; creates no out_dir
  check_topic_segment(camera);
  tofpipe::outputs::FileWriterOptions options;
  options.camera = camera;
  options.out_dir = out_dir;
  options.every_n = every_n;
  options.decimation = static_cast<std::uint32_t>(decimation);
  options.depth_range_m = static_cast<float>(depth_range_m);
  options.amplitude_range = static_cast<float>(amplitude_range);
  options.queue_depth = queue_depth;
  try {
    options.formats = tofpipe::outputs::parse_output_formats(formats_param);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("file_writer: parameter ") + e.what());
  }
  std::optional<tofpipe::outputs::FrameFileWriter> writer;
  try {
    writer.emplace(options, [&node](std::string_view kind, const std::string& text) {
      if (kind == "files") {
        node.log().info("first files written: {}", text);
      } else {
        node.log().error("{}", text);
      }
    });
  } catch (const std::exception& e) {
    throw ConfigError(std::string("file_writer: parameter ") + e.what());
  }

  // ---- setup: topics ----
  // Queue 1: the writer wants the newest frame, and each queued sample holds a chunk of the
  // pool that RangeFrame, PointCloud and GroundTruth share (config/roudi.toml).
  const std::string prefix = "/tofpipe/" + camera;
  auto range_in =
      node.subscribe<tofpipe::msgs::RangeFrame>(prefix + "/range", {.queue_capacity = 1});
  std::optional<tofpipe::runtime::Input<tofpipe::msgs::PointCloud>> points_in;
  if (options.formats.needs_cloud()) {
    points_in.emplace(
        node.subscribe<tofpipe::msgs::PointCloud>(prefix + "/points", {.queue_capacity = 1}));
  }
  std::error_code ec;
  const std::string where = std::filesystem::absolute(out_dir, ec).lexically_normal().string();
  node.log().info("writing every {} frame(s) of {}{} to {} as {} (point clouds decimated by {})",
                  every_n, range_in.topic(), points_in ? " + " + points_in->topic() : "",
                  ec ? out_dir : where, options.formats.to_string(), decimation);

  // ---- run ----
  // Clouds are always taken at once (a held chunk is pool memory); range frames one at a time
  // and not while a written frame still waits for its cloud, which the range node publishes
  // right after the range frame.
  const auto cloud_timeout_ns = static_cast<std::int64_t>(cloud_timeout_ms * 1e6);
  std::int64_t awaiting_since_ns = 0;
  node.set_running();
  while (!tofpipe::runtime::shutdown_requested()) {
    node.housekeeping();
    bool took = false;
    if (points_in) {
      while (true) {
        auto cloud = points_in->take();
        if (!cloud) break;
        writer->offer_cloud(cloud.value().get());
        took = true;
      }
    }
    if (!writer->awaiting_cloud()) {
      auto range = range_in.take();
      if (range) {
        writer->offer_range(range.value().get());
        took = true;
        if (writer->awaiting_cloud()) awaiting_since_ns = tofpipe::runtime::now_ns();
      }
    } else if (tofpipe::runtime::now_ns() - awaiting_since_ns > cloud_timeout_ns) {
      writer->abandon_cloud();
    }
    if (took) continue;
    if (writer->awaiting_cloud()) {
      points_in->wait(std::chrono::milliseconds(10));
    } else {
      range_in.wait(std::chrono::milliseconds(20));
    }
  }
  writer->flush();
  const auto c = writer->counters();
  node.log().info(
      "{} range frames received, {} selected, {} written ({} files) to {}; dropped {} (buffers "
      "busy), {} without cloud, {} rejected, {} write errors",
      c.ranges_offered, c.frames_selected, c.frames_written, c.files_written, ec ? out_dir : where,
      c.dropped_queue_full, c.clouds_missing, c.rejected, c.write_errors);
  if (c.write_errors > 0) node.set_error(std::to_string(c.write_errors) + " files not written");
  return node.finish();
}

}  // namespace

int main(int argc, char** argv) {
  return tofpipe::runtime::node_main("file_writer", argc, argv, run);
}
