// sim: publishes what the capture node will publish — RawFrames following the capture plan — plus
// the exact GroundTruth, from a simulated scene (tofpipe::sim, docs/sim-node.md).
//
//   tofpipe launch launch/sim_raw.yaml scene:=sim/scenes/corner.yaml rate:=30 seed:=7
//
// Setup: load and validate the scene (a bad file: its error, exit 2), apply the launch file's plan
// parameters, build one Simulator per worker, advertise /tofpipe/<camera>/raw and
// /tofpipe/<camera>/ground_truth, subscribe to the CapturePlan topic, pre-render once (a progress
// bar on stderr; NodeStatus keeps going meanwhile; the other workers reuse the render).
// Run: worker w fills frames w, w + N, ... into loans (frame_workers.hpp); each tick at `rate`
// (or as fast as possible) publishes the next frame in order, stamped at publish. A plan from the
// topic is checked against the scene and applied from the next frame handed out, or logged and
// ignored. Deterministic: frame i is a function of (seed, plan, i) only, whatever the workers.
#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "frame_workers.hpp"
#include "tofpipe/msgs/capture_plan.hpp"
#include "tofpipe/msgs/ground_truth.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/runtime/node.hpp"
#include "tofpipe/sim/capture_plan.hpp"
#include "tofpipe/sim/progress_bar.hpp"
#include "tofpipe/sim/scene_loader.hpp"
#include "tofpipe/sim/scene_lookup.hpp"
#include "tofpipe/sim/simulator.hpp"
#include "tofpipe/transport/runtime.hpp"

namespace {

namespace fs = std::filesystem;
using tofpipe::runtime::ConfigError;
using tofpipe::runtime::Node;

/// `camera` is an index ("0") or a camera name ("tof0").
std::uint32_t camera_index(const tofpipe::sim::Scene& scene, const std::string& camera) {
  if (const auto index = tofpipe::sim::find_camera(scene, camera)) return *index;
  throw ConfigError("sim: parameter camera: no camera '" + camera + "' in scene '" + scene.name +
                    "' (cameras: " + tofpipe::sim::camera_list(scene) + ")");
}

void check_topic_segment(const std::string& camera_name) {
  for (const char c : camera_name) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_') {
      throw ConfigError("sim: camera name '" + camera_name +
                        "' cannot be a topic segment (use [A-Za-z0-9_])");
    }
  }
}

int run(Node& node) {
  // ---- setup: parameters ----
  const std::string scene_param = node.declare_string(
      "scene", "sim/scenes/mirror_wall.yaml",
      "scene file (relative to the working directory, else to the source tree)");
  const std::string camera_param =
      node.declare_string("camera", "0", "camera of the scene: index or name");
  const auto seed =
      node.declare<std::int64_t>("seed", -1, "", -1, std::numeric_limits<std::int64_t>::max(),
                                 "random seed; -1 keeps the scene's render.seed");
  const double rate_param = node.declare<double>(
      "rate", 0.0, "Hz", 0.0, 10000.0, "frame rate; 0 = the capture plan's (the scene's)");
  const bool realtime = node.declare_bool(
      "realtime", true, "sleep to the frame rate (false: publish as fast as possible)");
  const bool loop =
      node.declare_bool("loop", true, "wrap the scene time at the scene's duration_s");
  const auto frames = node.declare<std::uint64_t>(
      "frames", 0, "frames", 0, std::numeric_limits<std::int64_t>::max(),
      "stop after this many frames (0: run until stopped)");
  const std::string plan_topic = node.declare_string("plan_topic", "/tofpipe/capture_plan",
                                                     "CapturePlan topic to follow (empty: none)");
  const auto threads = node.declare<std::int64_t>(
      "threads", 2, "", 1, 8, "frames filled in parallel, one Simulator each (2 on 2 cores)");
  const auto worker_nice = node.declare<std::int64_t>(
      "worker_nice", 10, "", 0, 19,
      "nice value of the frame workers: the camera stand-in yields the cores to the pipeline "
      "(frames are stamped at publish; 0 = normal priority); moot under worker_scheduling idle");
  const std::string worker_scheduling = node.declare_string(
      "worker_scheduling", "idle",
      "frame workers' policy: idle (SCHED_IDLE: they run only on cores the pipeline leaves idle) "
      "or normal (with worker_nice)",
      {"idle", "normal"});
  // The capture plan from the launch file: these replace the camera's `capture:` block of the
  // scene (0 / -1 / "" keep the scene's value); a CapturePlan topic still overrides them later.
  const double base_frequency_hz = node.declare<double>("base_frequency_hz", 0.0, "Hz", 0.0, 1e9,
                                                        "plan: base frequency f (0 = the scene's)");
  const auto order =
      node.declare<std::int64_t>("order", -1, "", -1, 8, "plan: harmonics 1..m (-1 = the scene's)");
  const double exposure_s = node.declare<double>("exposure_s", 0.0, "s", 0.0, 1.0,
                                                 "plan: exposure per quad (0 = the scene's)");
  const std::string zeroth_moment =
      node.declare_string("zeroth_moment", "", "plan: how b_0 is captured (empty = the scene's)",
                          {"", "low_frequency", "unmodulated", "estimated"});
  const std::string phase_scheme = node.declare_string(
      "phase_scheme", "", "plan: in-exposure phase scheme (empty = the scene's)",
      {"", "single", "harmonic_cancellation", "arccos"});
  const auto phase_steps = node.declare<std::int64_t>(
      "phase_steps", 0, "", 0, 64, "plan: sub-exposures of the phase scheme (0 = the scene's)");

  // ---- setup: scene and simulator (before any topic: a bad scene exits 2 without RouDi) ----
  const std::string scene_path = tofpipe::sim::resolve_source_path(scene_param, TOFPIPE_SOURCE_DIR);
  tofpipe::sim::Scene scene;
  try {
    scene = tofpipe::sim::load_scene(scene_path);
  } catch (const tofpipe::sim::SceneError& e) {
    throw ConfigError(std::string("sim: parameter scene: ") + e.what());
  }
  if (seed >= 0) scene.render.seed = static_cast<std::uint64_t>(seed);
  {
    tofpipe::sim::CaptureSpec& capture = scene.cameras[camera_index(scene, camera_param)].capture;
    if (base_frequency_hz > 0.0) capture.base_frequency_hz = base_frequency_hz;
    if (order >= 0) capture.order = static_cast<std::uint32_t>(order);
    if (exposure_s > 0.0) capture.exposure_s = exposure_s;
    if (zeroth_moment == "low_frequency")
      capture.zeroth_moment = tofpipe::sim::ZerothMoment::low_frequency;
    if (zeroth_moment == "unmodulated")
      capture.zeroth_moment = tofpipe::sim::ZerothMoment::unmodulated;
    if (zeroth_moment == "estimated") capture.zeroth_moment = tofpipe::sim::ZerothMoment::estimated;
    if (phase_scheme == "single") capture.phase_scheme = tofpipe::sim::PhaseScheme::single;
    if (phase_scheme == "harmonic_cancellation") {
      capture.phase_scheme = tofpipe::sim::PhaseScheme::harmonic_cancellation;
    }
    if (phase_scheme == "arccos") capture.phase_scheme = tofpipe::sim::PhaseScheme::arccos;
    if (phase_steps > 0) capture.phase_steps = static_cast<std::uint32_t>(phase_steps);
  }
  const std::uint32_t camera = camera_index(scene, camera_param);
  const std::string camera_name = scene.cameras[camera].name;
  check_topic_segment(camera_name);
  // One Simulator per worker (frame_workers.hpp); each is deterministic, so N of them give the
  // frames one would.
  std::vector<std::unique_ptr<tofpipe::sim::Simulator>> sims;
  try {
    for (std::int64_t w = 0; w < threads; ++w) {
      sims.push_back(std::make_unique<tofpipe::sim::Simulator>(
          scene, tofpipe::sim::SimulatorOptions{.camera = camera, .loop = loop}));
    }
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("sim: scene ") + scene_path + ": " + e.what());
  } catch (const tofpipe::sim::SceneError& e) {
    throw ConfigError(std::string("sim: scene ") + scene_path + ": " + e.what());
  }
  tofpipe::sim::Simulator& sim = *sims.front();
  const double rate_hz = rate_param > 0.0 ? rate_param : 1.0 / sim.frame_period_s();

  // ---- setup: topics ----
  const std::string prefix = "/tofpipe/" + camera_name;
  auto raw_out = node.advertise<tofpipe::msgs::RawFrame>(prefix + "/raw");
  auto truth_out = node.advertise<tofpipe::msgs::GroundTruth>(prefix + "/ground_truth");
  std::optional<tofpipe::runtime::Input<tofpipe::msgs::CapturePlan>> plan_in;
  if (!plan_topic.empty()) {
    plan_in.emplace(node.subscribe<tofpipe::msgs::CapturePlan>(
        plan_topic, {.queue_capacity = 2, .history_request = 1}));
  }
  const auto& cam = sim.camera_spec();
  node.log().info("scene '{}' ({}), camera {} '{}' {}x{}, {} quads per frame, seed {}", scene.name,
                  scene_path, camera, camera_name, cam.width, cam.height, sim.quad_count(),
                  scene.render.seed);

  // ---- setup: the pre-render (NodeStatus keeps being published meanwhile) ----
  tofpipe::sim::ProgressBar bar("sim: render " + scene.name);
  {
    // The render and the sensor precompute run on a helper thread while this one keeps publishing
    // NodeStatus (a launcher and `tofpipe node list` see the node alive, STARTING) and draws the
    // bar. The other workers take the same render (no second render), precomputing in parallel.
    std::atomic<std::uint64_t> done{0}, total{0};
    std::atomic<bool> finished{false};
    std::string error;
    std::thread helper([&] {
      try {
        sim.prepare([&](std::uint64_t d, std::uint64_t t) {
          total = t;
          done = d;
        });
        std::vector<std::thread> others;
        std::vector<std::string> errors(sims.size());
        for (std::size_t w = 1; w < sims.size(); ++w) {
          others.emplace_back([&, w] {
            try {
              sims[w]->prepare_from(sim);
            } catch (const std::exception& e) {
              errors[w] = e.what();
            }
          });
        }
        for (auto& t : others) t.join();
        for (const auto& e : errors) {
          if (!e.empty()) error = e;
        }
      } catch (const std::exception& e) {
        error = e.what();
      }
      finished = true;
    });
    while (!finished) {
      node.housekeeping();
      bar(done.load(), total.load());
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    helper.join();
    if (!error.empty()) throw std::runtime_error("sim: pre-render failed: " + error);
  }
  bar.finish();
  node.log().info(
      "pre-render {:.2f} s ({}); publishing {} and {} at {} ({} Hz), frames {}", bar.elapsed_s(),
      scene.is_static() ? "static: rendered once" : "moving: per frame", raw_out.topic(),
      truth_out.topic(), realtime ? "real-time rate" : "as fast as possible", rate_hz,
      frames == 0 ? std::string("until stopped") : std::to_string(frames));

  // ---- run: worker w fills frames w, w + N, ...; this thread publishes them in order ----
  using RawLoan = tofpipe::transport::Loan<tofpipe::msgs::RawFrame>;
  using TruthLoan = tofpipe::transport::Loan<tofpipe::msgs::GroundTruth>;
  const std::size_t n = sims.size();
  std::vector<std::optional<RawLoan>> raw_loans(n);
  std::vector<std::optional<TruthLoan>> truth_loans(n);
  std::vector<std::uint64_t> slot_index(n, 0);
  std::vector<bool> slot_plan_due(n, false);
  std::unique_ptr<tofpipe::msgs::CapturePlan> latest_plan;
  std::uint64_t published = 0;
  std::uint64_t dropped = 0;     // frames lost to loan failures (the pool is exhausted)
  std::uint64_t next_index = 0;  // the next frame index to hand to a worker
  const bool idle_workers = worker_scheduling == "idle";
  bool idle_warned = false;
  tofpipe::nodes::FrameWorkers workers(n, static_cast<int>(worker_nice), idle_workers);
  if (idle_workers)
    node.log().info("{} frame workers, asking for SCHED_IDLE", n);
  else
    node.log().info("{} frame workers at nice {}", n, worker_nice);

  auto assign = [&](std::size_t w) {
    if (frames != 0 && next_index >= frames) return;
    const std::uint64_t index = next_index++;
    if (slot_plan_due[w] && latest_plan) {
      sims[w]->set_plan(*latest_plan);  // checked on arrival; this worker is idle now
      slot_plan_due[w] = false;
    }
    auto raw = raw_out.loan();
    auto truth = truth_out.loan();
    if (!raw || !truth) {
      node.set_message(std::string("loan failed: ") + std::string(tofpipe::transport::to_string(
                                                          !raw ? raw.code() : truth.code())));
      ++dropped;  // this frame is dropped: a sequence gap downstream
      return;
    }
    raw_loans[w].emplace(std::move(raw.value()));
    truth_loans[w].emplace(std::move(truth.value()));
    slot_index[w] = index;
    tofpipe::msgs::RawFrame* raw_message = &**raw_loans[w];
    tofpipe::msgs::GroundTruth* truth_message = &**truth_loans[w];
    tofpipe::sim::Simulator* worker_sim = sims[w].get();
    workers.assign(w, [=] { worker_sim->frame(index, *raw_message, *truth_message); });
  };
  for (std::size_t w = 0; w < n; ++w) assign(w);

  std::size_t turn = 0;  // the worker whose frame is published next (index order)
  auto tick = [&](std::uint64_t) {
    if (plan_in) {
      while (true) {
        auto sample = plan_in->take();
        if (!sample) break;
        const tofpipe::msgs::CapturePlan& plan = *sample.value();
        const std::string why = tofpipe::sim::check_plan(scene, plan);
        if (why.empty()) {
          latest_plan = std::make_unique<tofpipe::msgs::CapturePlan>(plan);
          std::fill(slot_plan_due.begin(), slot_plan_due.end(), true);
          node.log().info("capture plan {} (revision {}) from {}: applied from frame {}",
                          plan.plan_id, plan.header.sequence, plan_in->topic(), next_index);
        } else {
          node.set_message("capture plan " + std::to_string(plan.plan_id) + " rejected: " + why);
        }
      }
    }
    const std::size_t w = turn;
    turn = (turn + 1) % n;
    std::string error;
    if (!workers.wait(w, error)) {
      assign(w);  // it had no loan last time: try again
      if (frames != 0 && published + dropped >= frames) {
        node.log().info("published {} frames ({} dropped for lack of loans): done", published,
                        dropped);
        tofpipe::runtime::request_shutdown();
      }
      return;
    }
    if (idle_workers && !idle_warned && workers.idle_scheduling_refused()) {
      idle_warned = true;
      node.log().warn("the kernel refused SCHED_IDLE for the frame workers: they run at nice {}",
                      worker_nice);
    }
    if (!error.empty()) {
      throw std::runtime_error("sim: frame " + std::to_string(slot_index[w]) + ": " + error);
    }
    // The frame represents the scene at this tick: stamp it now (mid-exposure of quad 0).
    sims[w]->stamp(**raw_loans[w], **truth_loans[w], tofpipe::transport::monotonic_now_ns());
    raw_out.publish(std::move(*raw_loans[w]));
    truth_out.publish(std::move(*truth_loans[w]));
    raw_loans[w].reset();
    truth_loans[w].reset();
    ++published;
    assign(w);
    if (frames != 0 && published + dropped >= frames) {
      node.log().info("published {} frames ({} dropped for lack of loans): done", published,
                      dropped);
      tofpipe::runtime::request_shutdown();
    }
  };
  if (realtime) return node.spin_at(rate_hz, tick);
  node.set_running();
  for (std::uint64_t index = 0; !tofpipe::runtime::shutdown_requested(); ++index) {
    node.housekeeping();
    tick(index);
  }
  return node.finish();
}

}  // namespace

int main(int argc, char** argv) {
  return tofpipe::runtime::node_main("sim", argc, argv, run);
}
