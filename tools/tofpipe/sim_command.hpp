// `tofpipe sim`: the simulator offline (docs/sim-node.md).
//   tofpipe sim render SCENE --out DIR [--frames N] [--camera NAME] [--seed S] [--transient]
//   tofpipe sim scenes [--dir DIR]
// `render` writes, per frame i (6 digits): frame_<i>_raw.exr (one FLOAT channel per quad,
// q00..qNN [DN], header + quads as attributes), frame_<i>_raw.json (the quad settings),
// frame_<i>_truth.exr (range, velocity, direct, indirect, return_count, return<r>.range/.weight),
// with --transient the transient cube (transient.exr for a static scene, frame_<i>_transient.exr
// for a moving one: one channel per path-length bin, transient_cube.hpp), and manifest.json
// (scene, camera, seed, plan, files, per-frame facts). Read them back with exr_image.hpp.
// Exit codes: 0 ok, 1 I/O failure, 2 bad scene or arguments (the loader's message).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace tofpipe::cli {

struct SimRenderOptions {
  std::string scene;         ///< scene file
  std::string out;           ///< output folder (created)
  std::uint64_t frames = 1;  ///< frames 0..frames-1
  std::string camera = "0";  ///< index or name
  std::int64_t seed = -1;    ///< -1: the scene's render.seed
  bool transient = false;    ///< also write the transient cube
  bool loop = true;          ///< wrap scene time at duration_s
  bool progress = true;      ///< progress bars on stderr
};

/// Registers `sim render` and `sim scenes` on the `tofpipe` app.
void add_sim_command(CLI::App& root);

/// The body of `sim render`; returns the exit code, messages to `err`, a summary to `out`.
int run_sim_render(const SimRenderOptions& options, std::ostream& out, std::ostream& err);

/// The body of `sim scenes`: one line per scene file of `dir` (name, file, description).
int run_sim_scenes(const std::string& dir, std::ostream& out, std::ostream& err);

}  // namespace tofpipe::cli
