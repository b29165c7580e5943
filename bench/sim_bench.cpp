// sim_bench: the simulator's cost per reference scene at 320×240 and 640×480 (issue 4,
// Performance; results in docs/sim-node.md):
//   BM_SimRender/<scene>/<w>x<h>      one Renderer::render of the scene at t = 0 (a fresh Simulator
//                                     per iteration; manual time = RenderStatistics::seconds)
//   BM_SimPrecompute/<scene>/<w>x<h>  SensorModel::precompute of that transient for the plan
//   BM_SimFrame/<scene>/<w>x<h>       static scenes: Simulator::frame = expose (re-noise) + fill
//                                     RawFrame and GroundTruth; frames/s is what the sim node can
//                                     sustain on one core
//   BM_SimMovingFrame/<scene>/<w>x<h> moving scenes: a whole frame (render + precompute + expose)
// Setup (scene loading, resizing, the first render) stays outside the timed loops.
//   build/bench/sim_bench --benchmark_filter='BM_SimFrame'
//   build/bench/sim_bench --scenes=mirror_wall,corner       (a subset of the scenes)
//   build/bench/sim_bench --scenes=mirror_wall,corner_range --benchmark_filter='BM_SimFrame/.*@'
//                                     the pipeline's plans: m = 3 @ 23 MHz and m = 4 @ 16 MHz
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/sim/capture_plan.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/sensor_model.hpp"
#include "tofpipe/sim/simulator.hpp"

namespace {

namespace fs = std::filesystem;
using tofpipe::sim::Scene;
using tofpipe::sim::Simulator;

/// The source tree from this file's path (CMake compiles it by absolute path).
fs::path source_dir() {
  return fs::path(__FILE__).parent_path().parent_path();
}

/// The scene at another resolution: width/height replaced, explicit intrinsics scaled (a field of
/// view stays a field of view), so the image covers the same view.
Scene at_resolution(Scene scene, std::uint32_t width, std::uint32_t height) {
  for (auto& cam : scene.cameras) {
    const double sx = double(width) / cam.width;
    const double sy = double(height) / cam.height;
    cam.intrinsics.fx *= sx;
    cam.intrinsics.cx *= sx;
    cam.intrinsics.fy *= sy;
    cam.intrinsics.cy *= sy;
    cam.width = width;
    cam.height = height;
  }
  return scene;
}

struct Case {
  std::string scene;
  std::uint32_t width = 0, height = 0;
  /// The plan of the pipeline's configurations (issue 5): harmonics m and base frequency f
  /// replace the scene camera's capture block; 0 keeps the scene's.
  std::uint32_t order = 0;
  double base_frequency_hz = 0;
  std::string label() const {
    std::string l = scene + "/" + std::to_string(width) + "x" + std::to_string(height);
    if (order > 0)
      l += "/m" + std::to_string(order) + "@" +
           std::to_string(int(std::lround(base_frequency_hz * 1e-6))) + "MHz";
    return l;
  }
};

/// One prepared Simulator per case, shared by the benchmarks of the case (rendered once).
std::map<std::string, std::unique_ptr<Simulator>>& prepared() {
  static std::map<std::string, std::unique_ptr<Simulator>> cache;
  return cache;
}

Scene load_case(const Case& c) {
  const Scene scene =
      tofpipe::sim::load_scene((source_dir() / "sim" / "scenes" / (c.scene + ".yaml")).string());
  Scene out = at_resolution(scene, c.width, c.height);
  if (c.order > 0) {
    out.cameras.front().capture.order = c.order;
    out.cameras.front().capture.base_frequency_hz = c.base_frequency_hz;
  }
  return out;
}

Simulator& simulator_for(const Case& c) {
  auto& slot = prepared()[c.label()];
  if (!slot) {
    slot = std::make_unique<Simulator>(load_case(c), tofpipe::sim::SimulatorOptions{});
    slot->prepare();
  }
  return *slot;
}

void sim_render(benchmark::State& state, const Case& c) {
  const Scene scene = load_case(c);
  double seconds = 0;
  for (auto _ : state) {
    auto sim = std::make_unique<Simulator>(scene, tofpipe::sim::SimulatorOptions{});
    sim->prepare();
    seconds = sim->render_statistics().seconds;
    state.SetIterationTime(seconds);
    prepared()[c.label()] = std::move(sim);
  }
  state.counters["render_s"] = seconds;
  state.counters["pixels"] = double(c.width) * c.height;
}

void sim_precompute(benchmark::State& state, const Case& c) {
  Simulator& sim = simulator_for(c);
  tofpipe::sim::SensorModel sensor(sim.scene(), sim.camera());
  std::vector<tofpipe::sim::QuadDrive> drives;
  tofpipe::sim::quad_drives(sim.scene(), sim.plan(), sim.camera(), 0, 0.0, drives);
  for (auto _ : state) {
    sensor.precompute(sim.transient(), drives);
    benchmark::ClobberMemory();
  }
  state.counters["quads"] = double(drives.size());
}

void sim_frame(benchmark::State& state, const Case& c) {
  Simulator& sim = simulator_for(c);
  auto raw = std::make_unique<tofpipe::msgs::RawFrame>();
  auto truth = std::make_unique<tofpipe::msgs::GroundTruth>();
  std::uint64_t index = 0;
  sim.frame(index++, *raw, *truth, 1);  // warm
  for (auto _ : state) {
    sim.frame(index, *raw, *truth, index + 1);
    ++index;
    benchmark::DoNotOptimize(raw->quad_images.data());
    benchmark::ClobberMemory();
  }
  state.counters["frames/s"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["quads"] = raw->quad_count;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> scenes = {"mirror_wall", "corner", "fig11b_emg",
                                     "projectile",  "fan",    "shared_room_2"};
  // --scenes=a,b picks a subset (ours; removed before Google Benchmark sees the arguments).
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--scenes=", 9) == 0) {
      scenes.clear();
      std::stringstream list(argv[i] + 9);
      for (std::string name; std::getline(list, name, ',');) scenes.push_back(name);
      continue;
    }
    args.push_back(argv[i]);
  }
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  for (const std::string& name : scenes) {
    Scene scene;
    try {
      scene =
          tofpipe::sim::load_scene((source_dir() / "sim" / "scenes" / (name + ".yaml")).string());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sim_bench: skipping %s: %s\n", name.c_str(), e.what());
      continue;
    }
    // Single-pixel studies (fig11*) keep their own size; the others run at both resolutions.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> sizes = {{320, 240}, {640, 480}};
    if (scene.cameras.front().width < 64)
      sizes = {{scene.cameras.front().width, scene.cameras.front().height}};
    for (const auto& [w, h] : sizes) {
      const Case c{name, w, h};
      benchmark::RegisterBenchmark(("BM_SimRender/" + c.label()).c_str(), sim_render, c)
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond)
          ->MinTime(0.5);
      benchmark::RegisterBenchmark(("BM_SimPrecompute/" + c.label()).c_str(), sim_precompute, c)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond)
          ->MinTime(0.5);
      if (scene.is_static()) {
        benchmark::RegisterBenchmark(("BM_SimFrame/" + c.label()).c_str(), sim_frame, c)
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond)
            ->MinTime(1.0);
      } else {
        benchmark::RegisterBenchmark(("BM_SimMovingFrame/" + c.label()).c_str(), sim_frame, c)
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond)
            ->MinTime(0.5);
      }
    }
    // The two plans of issue 5's pipeline targets, at the pipeline's 320×240: the sim node's CPU
    // per frame in each (m = 3 @ 23 MHz: 16 quads; m = 4 @ 16 MHz: 20 quads).
    if (scene.is_static() && (name == "mirror_wall" || name == "corner_range")) {
      for (const auto& [order, hz] : {std::pair{3u, 23e6}, std::pair{4u, 16e6}}) {
        const Case c{name, 320, 240, order, hz};
        benchmark::RegisterBenchmark(("BM_SimFrame/" + c.label()).c_str(), sim_frame, c)
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond)
            ->MinTime(1.0);
      }
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
