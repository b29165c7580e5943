// External transient cubes (issue 4 §1): a time-resolved impulse response per pixel rendered by
// another transient renderer, read from NumPy .npy (shape (H, W, T), float32/float64, C order) or
// OpenEXR (a scanline image of width W and height H with one FLOAT channel per time bin, named
// "t0000", "t0001", … — four digits at least, no other channels; HALF channels are read too; see
// docs/sim-light-transport.md), with its bin width in optical path length [m].
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tofpipe/sim/scene.hpp"
#include "tofpipe/sim/transient.hpp"

namespace tofpipe::sim {

struct TransientCube {
  std::uint32_t width = 0, height = 0, bins = 0;
  std::vector<float> values;  ///< [(y·width + x)·bins + t]
};

/// Reads a cube; throws std::runtime_error naming the file and what is wrong (missing, not a
/// cube, wrong dtype or rank, NaN/negative values).
TransientCube read_transient_cube(const std::string& path, CubeFormat format);
/// Writes a cube (tests, `tofpipe sim render --transient`).
void write_transient_cube(const std::string& path, CubeFormat format, const TransientCube& cube);

/// Fills `out` from a cube: the bins become out's continuous part for light `light`, the ground
/// truth comes from the first bin above `first_return_fraction` of the pixel's peak.
void transient_image_from_cube(const TransientCube& cube, const TransientCubeSpec& spec,
                               std::uint8_t light, TransientImage& out,
                               double first_return_fraction = 0.1);

}  // namespace tofpipe::sim
