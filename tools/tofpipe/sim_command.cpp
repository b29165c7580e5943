// `tofpipe sim render` and `tofpipe sim scenes` (sim_command.hpp).
#include "sim_command.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/sim/capture_plan.hpp"
#include "tofpipe/sim/exr_image.hpp"
#include "tofpipe/sim/progress_bar.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/scene_lookup.hpp"
#include "tofpipe/sim/simulator.hpp"
#include "tofpipe/sim/transient_binning.hpp"
#include "tofpipe/sim/transient_cube.hpp"

#ifndef TOFPIPE_SOURCE_DIR
#define TOFPIPE_SOURCE_DIR "."
#endif

namespace tofpipe::cli {
namespace {

namespace fs = std::filesystem;
using runtime::kExitOk;
using runtime::kExitRuntimeFailure;
using runtime::kExitUsageError;

std::string json_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", static_cast<unsigned>(c));
      out += buffer;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::string frame_stem(std::uint64_t index) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "frame_%06llu", static_cast<unsigned long long>(index));
  return buffer;
}

std::string resolve(const std::string& path) {
  return sim::resolve_source_path(path, TOFPIPE_SOURCE_DIR);
}

std::uint32_t camera_index(const sim::Scene& scene, const std::string& camera, std::string& error) {
  if (const auto index = sim::find_camera(scene, camera)) return *index;
  error = "--camera " + camera + ": no such camera in scene '" + scene.name +
          "' (cameras: " + sim::camera_list(scene) + ")";
  return 0;
}

std::string plan_json(const msgs::CapturePlan& plan, std::uint32_t device) {
  std::ostringstream out;
  out << "{\"plan_id\": " << plan.plan_id << ", \"device_count\": " << plan.device_count
      << ", \"device\": " << device << ", \"frames_per_cycle\": " << plan.frames_per_cycle
      << ", \"quads_per_frame\": " << plan.quads_per_frame
      << ", \"frame_period_s\": " << json_number(plan.frame_period_s)
      << ", \"slot_duration_s\": " << json_number(plan.slot_duration_s) << ", \"device_ids\": [";
  for (std::uint32_t d = 0; d < plan.device_count; ++d) {
    out << (d == 0 ? "" : ", ") << plan.device_ids[d];
  }
  out << "]}";
  return out.str();
}

/// The quads of a frame without its exposure stamps: the plan as the manifest records it.
std::string plan_quads_json(const msgs::RawFrame& raw) {
  auto copy = std::make_unique<msgs::RawFrame>();
  copy->quad_count = raw.quad_count;
  copy->quads = raw.quads;
  for (auto& q : copy->quads) q.stamp_exposure_start_ns = 0;
  return sim::quad_settings_json(*copy);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream file(path);
  file << text;
  if (!file) throw std::runtime_error(path.string() + ": cannot write");
}

}  // namespace

int run_sim_render(const SimRenderOptions& options, std::ostream& out, std::ostream& err) {
  const std::string scene_path = resolve(options.scene);
  sim::Scene scene;
  try {
    scene = sim::load_scene(scene_path);
  } catch (const sim::SceneError& e) {
    err << "tofpipe sim render: error: " << e.what() << "\n";
    return kExitUsageError;
  }
  if (options.seed >= 0) scene.render.seed = static_cast<std::uint64_t>(options.seed);
  std::string error;
  const std::uint32_t camera = camera_index(scene, options.camera, error);
  if (!error.empty()) {
    err << "tofpipe sim render: error: " << error << "\n";
    return kExitUsageError;
  }
  std::optional<sim::Simulator> simulator;
  try {
    simulator.emplace(scene, sim::SimulatorOptions{.camera = camera, .loop = options.loop});
  } catch (const std::exception& e) {
    err << "tofpipe sim render: error: " << scene_path << ": " << e.what() << "\n";
    return kExitUsageError;
  }
  sim::Simulator& sim = *simulator;
  try {
    const fs::path dir(options.out);
    fs::create_directories(dir);
    {
      sim::ProgressBar bar("render " + scene.name);
      sim.prepare([&](std::uint64_t done, std::uint64_t total) {
        if (options.progress) bar(done, total);
      });
      if (options.progress) bar.finish();
    }
    auto raw = std::make_unique<msgs::RawFrame>();
    auto truth = std::make_unique<msgs::GroundTruth>();
    std::ostringstream frames_json;
    std::string transient_json = "null";
    sim::ProgressBar bar("frames " + scene.name);
    for (std::uint64_t i = 0; i < options.frames; ++i) {
      // Offline frames carry stamps of the scene clock: frame start i·period [ns].
      const auto stamp =
          static_cast<std::uint64_t>(static_cast<double>(i) * sim.frame_period_s() * 1e9);
      sim.frame(i, *raw, *truth, stamp);
      const std::string stem = frame_stem(i);
      sim::write_raw_frame_exr((dir / (stem + "_raw.exr")).string(), *raw);
      write_text(dir / (stem + "_raw.json"),
                 "{\"sequence\": " + std::to_string(raw->header.sequence) +
                     ", \"sensor_id\": " + std::to_string(raw->header.sensor_id) +
                     ", \"capture_plan_id\": " + std::to_string(raw->header.capture_plan_id) +
                     ", \"frame_id\": " + json_string(msgs::get_string(raw->header.frame_id)) +
                     ", \"width\": " + std::to_string(raw->width) +
                     ", \"height\": " + std::to_string(raw->height) +
                     ", \"saturation_level\": " + std::to_string(raw->saturation_level) +
                     ", \"quads\": " + sim::quad_settings_json(*raw) + "}\n");
      sim::write_ground_truth_exr((dir / (stem + "_truth.exr")).string(), *truth);
      std::string transient_file;
      if (options.transient && (i == 0 || !scene.is_static())) {
        const double bin_width = scene.render.bin_width_m;
        const sim::BinnedTransient cube =
            sim::bin_transient(sim.transient(), scene, camera, bin_width);
        transient_file = scene.is_static() ? "transient.exr" : stem + "_transient.exr";
        sim::write_transient_cube((dir / transient_file).string(), sim::CubeFormat::exr, cube.cube);
        if (i == 0) {
          transient_json =
              "{\"file\": " +
              json_string(scene.is_static() ? transient_file : "frame_<i>_transient.exr") +
              ", \"format\": \"exr\", \"start_m\": " + json_number(cube.start_m) +
              ", \"bin_width_m\": " + json_number(cube.bin_width_m) +
              ", \"bins\": " + std::to_string(cube.cube.bins) +
              ", \"unit\": \"weight a.u. per bin, this camera's lights\"}";
        }
      }
      const sim::ExposureInfo& info = sim.last_exposure();
      frames_json << (i == 0 ? "\n    " : ",\n    ") << "{\"index\": " << i
                  << ", \"scene_time_s\": " << json_number(sim.scene_time_s(i))
                  << ", \"raw\": " << json_string(stem + "_raw.exr")
                  << ", \"raw_sidecar\": " << json_string(stem + "_raw.json")
                  << ", \"truth\": " << json_string(stem + "_truth.exr") << ", \"transient\": "
                  << (transient_file.empty() ? std::string("null") : json_string(transient_file))
                  << ", \"outlier\": " << (info.outlier ? "true" : "false")
                  << ", \"glitch_phase_rad\": " << json_number(info.glitch_phase_rad)
                  << ", \"drift_delay_s\": " << json_number(info.drift_delay_s)
                  << ", \"saturated_pixels\": " << info.saturated_pixels << "}";
      if (options.progress) bar(i + 1, options.frames);
    }
    const sim::CameraSpec& cam = sim.camera_spec();
    const sim::RenderStatistics& stats = sim.render_statistics();
    std::ostringstream manifest;
    manifest << "{\n  \"format\": \"tofpipe sim render v1\",\n"
             << "  \"scene\": {\"name\": " << json_string(scene.name)
             << ", \"file\": " << json_string(fs::absolute(scene_path).string())
             << ", \"description\": " << json_string(scene.description)
             << ", \"static\": " << (scene.is_static() ? "true" : "false")
             << ", \"duration_s\": " << json_number(scene.duration_s) << "},\n"
             << "  \"camera\": {\"index\": " << camera << ", \"name\": " << json_string(cam.name)
             << ", \"sensor_id\": " << cam.sensor_id << ", \"width\": " << cam.width
             << ", \"height\": " << cam.height << "},\n"
             << "  \"seed\": " << scene.render.seed << ",\n"
             << "  \"loop\": " << (options.loop ? "true" : "false") << ",\n"
             << "  \"zeroth_moment_gain_dn_per_au\": " << json_number(sim.zeroth_moment_gain())
             << ",\n"
             << "  \"plan\": "
             << plan_json(sim.plan(), sim::plan_device_index(sim.plan(), cam.sensor_id)) << ",\n"
             << "  \"quads\": " << plan_quads_json(*raw) << ",\n"
             << "  \"render\": {\"seconds_last\": " << json_number(stats.seconds)
             << ", \"direct_returns\": " << stats.direct_returns
             << ", \"mirror_returns\": " << stats.mirror_returns
             << ", \"indirect_samples\": " << stats.indirect_samples
             << ", \"medium_samples\": " << stats.medium_samples << "},\n"
             << "  \"transient\": " << transient_json << ",\n"
             << "  \"channels\": {\"raw\": \"q00..qNN FLOAT [DN]\", \"truth\": \"range [m], "
                "velocity (m/s, > 0 approaching), direct, indirect [b_0 units], return_count, "
                "return<r>.range [m], return<r>.weight [b_0 units]\"},\n"
             << "  \"frames\": [" << frames_json.str() << "\n  ]\n}\n";
    write_text(dir / "manifest.json", manifest.str());
    out << "tofpipe sim render: " << options.frames << " frame(s) of scene '" << scene.name
        << "' camera '" << cam.name << "' (" << cam.width << "x" << cam.height << ", "
        << sim.quad_count() << " quads) written to " << dir.string() << "\n";
  } catch (const std::exception& e) {
    err << "tofpipe sim render: error: " << e.what() << "\n";
    return kExitRuntimeFailure;
  }
  return kExitOk;
}

int run_sim_scenes(const std::string& dir_option, std::ostream& out, std::ostream& err) {
  const fs::path dir(resolve(dir_option));
  if (!fs::is_directory(dir)) {
    err << "tofpipe sim scenes: error: " << dir.string() << " is not a folder\n";
    return kExitUsageError;
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  int bad = 0;
  for (const fs::path& file : files) {
    try {
      const sim::Scene scene = sim::load_scene(file.string());
      const sim::CameraSpec& cam = scene.cameras.front();
      char line[160];
      std::snprintf(line, sizeof line, "%-22s %-26s %zu cam %ux%u %s", scene.name.c_str(),
                    file.filename().string().c_str(), scene.cameras.size(), cam.width, cam.height,
                    scene.is_static() ? "static" : "moving");
      out << line << "  " << scene.description << "\n";
    } catch (const std::exception& e) {
      ++bad;
      out << file.filename().string() << "  (invalid: " << e.what() << ")\n";
    }
  }
  return bad == 0 ? kExitOk : kExitRuntimeFailure;
}

void add_sim_command(CLI::App& root) {
  CLI::App* sim =
      root.add_subcommand("sim", "The simulator offline: render scenes to files, list scenes");
  sim->require_subcommand(1);

  auto options = std::make_shared<SimRenderOptions>();
  CLI::App* render = sim->add_subcommand(
      "render",
      "Render a scene to DIR: per frame raw quads (EXR, one FLOAT channel per quad + JSON "
      "sidecar), ground truth (EXR), optionally the transient cube (EXR), and manifest.json");
  render->add_option("scene", options->scene, "scene file (sim/scenes/*.yaml)")->required();
  render->add_option("--out", options->out, "output folder (created)")->required();
  render->add_option("--frames", options->frames, "number of frames")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1000000}))
      ->capture_default_str();
  render->add_option("--camera", options->camera, "camera: index or name")->capture_default_str();
  render->add_option("--seed", options->seed, "random seed (-1: the scene's render.seed)")
      ->capture_default_str();
  render->add_flag("--transient", options->transient, "also write the transient cube");
  render->add_flag("!--no-loop", options->loop, "do not wrap the scene time at duration_s");
  render->add_flag("!--no-progress", options->progress, "no progress bars");
  render->callback([options] {
    const int code = run_sim_render(*options, std::cout, std::cerr);
    exit_with(code);
  });

  auto dir = std::make_shared<std::string>("sim/scenes");
  CLI::App* scenes =
      sim->add_subcommand("scenes", "List the scenes of a folder with their descriptions");
  scenes->add_option("--dir", *dir, "folder of scene files")->capture_default_str();
  scenes->callback([dir] { exit_with(run_sim_scenes(*dir, std::cout, std::cerr)); });
}

}  // namespace tofpipe::cli
