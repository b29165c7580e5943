#!/usr/bin/env python3
"""Writes transient_cube_example.npy: a small external transient cube (H, W, T) = (24, 32, 128),
float32, C order, as another transient renderer would export it (issue 4 §1, "An external
transient cube"). Bins of 0.05 m optical path length starting at 2.0 m (2.0 .. 8.4 m).

Content, per pixel (x, y): a tilted diffuse plane seen by a 32 × 24 camera with a 40° horizontal
field of view, lit by a colocated light of power 1 (scene.hpp photometric scale):
  * the direct return: weight w = P·ρ/π·cos θ_i/d² (ρ = 0.8), a Dirac at path 2·d deposited into
    the two bins around it by linear interpolation (so its centroid is exact);
  * a diffuse interreflection tail: 15 % of w spread as an exponential of mean 0.6 m starting at
    2·d + 0.2 m (the shape a one-bounce render of a corner gives).
Deterministic (no randomness); rerun to regenerate with a python3 that has NumPy (Debian
python3-numpy):  /usr/bin/python3 sim/scenes/make_example_cube.py
"""
import math
import os

import numpy as np

WIDTH, HEIGHT, BINS = 32, 24, 128
BIN_WIDTH_M, START_M = 0.05, 2.0
FOV_DEG = 40.0


def main():
    fx = (WIDTH / 2) / math.tan(math.radians(FOV_DEG / 2))
    cube = np.zeros((HEIGHT, WIDTH, BINS), dtype=np.float64)
    # Plane through (0, 0, 2.2) (optical frame: z forward, x right, y down) with normal tilted
    # 25° about the y axis towards the camera.
    tilt = math.radians(25.0)
    normal = np.array([math.sin(tilt), 0.0, -math.cos(tilt)])
    point = np.array([0.0, 0.0, 2.2])
    centres = START_M + (np.arange(BINS) + 0.5) * BIN_WIDTH_M
    for y in range(HEIGHT):
        for x in range(WIDTH):
            ray = np.array([(x + 0.5 - WIDTH / 2) / fx, (y + 0.5 - HEIGHT / 2) / fx, 1.0])
            ray /= np.linalg.norm(ray)
            d = float(np.dot(point, normal) / np.dot(ray, normal))
            cos_i = abs(float(np.dot(ray, normal)))
            weight = 1.0 * 0.8 / math.pi * cos_i / d**2
            path = 2.0 * d
            # Direct Dirac, split between the two nearest bin centres.
            position = (path - START_M) / BIN_WIDTH_M - 0.5
            lower = int(math.floor(position))
            frac = position - lower
            if 0 <= lower < BINS - 1:
                cube[y, x, lower] += weight * (1.0 - frac)
                cube[y, x, lower + 1] += weight * frac
            # Interreflection tail: exponential of mean 0.6 m, integrated per bin.
            onset = path + 0.2
            lo = np.maximum(centres - BIN_WIDTH_M / 2, onset)
            hi = np.maximum(centres + BIN_WIDTH_M / 2, onset)
            cube[y, x, :] += 0.15 * weight * (np.exp(-(lo - onset) / 0.6) - np.exp(-(hi - onset) / 0.6))
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "transient_cube_example.npy")
    np.save(out, cube.astype(np.float32))
    print(f"wrote {out}: shape {cube.shape}, {os.path.getsize(out)} bytes, "
          f"total weight per pixel {cube.sum(axis=2).min():.4f}..{cube.sum(axis=2).max():.4f}")


if __name__ == "__main__":
    main()
