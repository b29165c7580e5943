// The range node's per-frame work (issue 5 §2): calibrated MomentFrames in, RangeFrames and
// organised point clouds out. A thin layer over core::BatchSolver (core/batch.hpp):
//   prepare(config, width, height, m, f)   setup: validates, allocates, starts the worker pool
//   process(moments, range, cloud)         per frame: noexcept, allocation-free, multithreaded
//
// Tiles. The frame's pixels (row-major) are cut into runs of kTilePixels consecutive pixels
// (whole rows of a 320-wide frame: 2560 px = 8 rows); the calling thread and threads − 1 pool
// workers take tiles from an atomic counter and run the one shared (const) BatchSolver on each.
// The tiles do not depend on the thread count and kTilePixels is a multiple of the solver's MESE
// batch (128 px), so the output is bit-identical for every thread count.
//
// Per pixel (RangeFrame.msg): range_m = radial distance along the pixel's ray of the first return
// [m] in [0, c/(2f)); amplitude, direct, indirect [moment units]; return_count; returns_* planes
// 0..max_returns − 1 = the returns above the relative threshold in ascending range (plane 0 = the
// first return: range_m, direct; core BatchOutputs::returns_range), 0 beyond return_count;
// confidence ∈ [0, 1] = lower/upper of the Karlsson–Georgiou bounds on the Poisson-smoothed
// density at the reported phase (seed 000 Sec. 5.2, core BatchSolver::confidence_at); range_lower_m
// / range_upper_m = the interval of ranges around the reported one where the upper bound of the
// smoothed density still reaches the lower bound at the reported range (docs/range.md); status =
// the incoming MomentFrame status where it is saturated / no_signal / outlier /
// invalid_measurement, else the solver's, else biased if the calibration biased the pixel.
//
// Point cloud: point = range_m · unit ray, ray = normalize((u − cx)/fx, (v − cy)/fy, 1), pixel
// centres at integer (u, v) (OpenCV's convention, the simulator's too), REP-103 optical frame.
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tofpipe/core/batch.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/point_cloud.hpp"
#include "tofpipe/msgs/range_frame.hpp"

namespace tofpipe::range {

/// Pinhole intrinsics [px] (REP-103 optical frame, pixel centres at integer coordinates).
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/// The simulator's convention (sim/src/renderer.cpp): fx = fy = ½·width / tan(½·fov), principal
/// point at the image centre ((width − 1)/2, (height − 1)/2).
Intrinsics intrinsics_from_fov(std::uint32_t width, std::uint32_t height, double fov_deg);

struct RangeConfig {
  core::Method method = core::Method::adaptive;
  /// Threads per frame including the caller; 0 = std::thread::hardware_concurrency().
  std::uint32_t threads = 0;
  /// Planes of returns_* in use (1..Limits.MAX_RETURNS); planes ≥ 1 cost only when asked for.
  std::uint32_t max_returns = 1;
  Intrinsics intrinsics{};
  /// Karlsson–Georgiou confidence (O(m³) per pixel: ≈ 1 µs/px at m = 4 on this box).
  bool compute_confidence = true;
  /// range_lower_m / range_upper_m from the bounds (≈ 3 µs/px at m = 4: off by default; when
  /// off both equal range_m).
  bool compute_range_interval = false;
  /// adaptive: core::BatchParams::adaptive_max_sparse_returns (sparse decisions with more
  /// returns are solved as diffuse, MESE; 0 = max(1, m − 2); m keeps every sparse decision).
  /// Overrides solver.adaptive_max_sparse_returns.
  std::uint32_t adaptive_max_sparse_returns = 0;
  /// Solver settings (relative threshold, biasing, noise σ of adaptive / two_frequency, Poisson
  /// r, ...). method, m, base_frequency_hz and compute_confidence are set by prepare().
  core::BatchParams solver{};
};

/// How much of the last frame got which status, for the node's log and `tofpipe evaluate`.
struct RangeStatistics {
  std::array<std::uint32_t, 11> status_counts{};  ///< per core::PixelStatus value
  std::uint32_t valid_points = 0;
};

/// msgs::RangeFrame::METHOD_* of a core::Method.
std::uint8_t method_constant(core::Method method) noexcept;

class RangePipeline {
 public:
  static constexpr std::size_t kTilePixels = 2560;
  static_assert(kTilePixels % core::BatchSolver::kMeseTilePixels == 0);

  RangePipeline() = default;
  ~RangePipeline();
  RangePipeline(const RangePipeline&) = delete;
  RangePipeline& operator=(const RangePipeline&) = delete;

  /// Validates (size ≤ Limits, m, f > 0, intrinsics > 0, max_returns, the solver's params) and
  /// allocates: the rays, the solver, the worker pool. Throws std::invalid_argument naming the
  /// field and value. May be called again (stops and restarts the pool).
  void prepare(const RangeConfig& config, std::uint32_t width, std::uint32_t height,
               std::uint32_t m, double base_frequency_hz);

  /// Whether `moments` has the prepared width, height, m and base frequency.
  bool matches(const msgs::MomentFrame& moments) const noexcept;

  /// One frame. Writes every field of `out` (and of `cloud` when non-null) for the prepared size;
  /// header copied from the moments (sequence: this pipeline's counter). Returns false (writing
  /// nothing) if not prepared or the frame does not match. noexcept, allocation-free.
  bool process(const msgs::MomentFrame& moments, msgs::RangeFrame& out,
               msgs::PointCloud* cloud) noexcept;

  const RangeConfig& config() const noexcept { return config_; }
  /// adaptive: the K_max the solver uses (adaptive_max_sparse_returns, 0 resolved).
  std::uint32_t adaptive_max_sparse_returns() const noexcept {
    return std::uint32_t(solver_.max_sparse_returns());
  }
  const RangeStatistics& last_statistics() const noexcept { return statistics_; }
  std::uint32_t width() const noexcept { return width_; }
  std::uint32_t height() const noexcept { return height_; }
  std::uint32_t m() const noexcept { return m_; }
  double base_frequency_hz() const noexcept { return base_frequency_hz_; }
  std::uint32_t thread_count() const noexcept { return thread_count_; }
  float unambiguous_range_m() const noexcept { return unambiguous_range_m_; }

 private:
  void stop_workers() noexcept;
  void worker_loop(std::uint32_t worker) noexcept;
  void run_tiles(std::uint32_t worker) noexcept;
  void process_tile(std::size_t begin, std::size_t end, std::uint32_t worker) noexcept;

  RangeConfig config_;
  core::BatchSolver solver_;
  std::uint32_t width_ = 0, height_ = 0, m_ = 0;
  double base_frequency_hz_ = 0;
  float unambiguous_range_m_ = 0;
  float meters_per_radian_ = 0;
  std::vector<float> ray_x_, ray_y_, ray_z_;  // unit rays per pixel
  bool prepared_ = false;
  std::uint64_t sequence_ = 0;
  RangeStatistics statistics_;

  // The frame being processed (set by process(), read by the tiles).
  const msgs::MomentFrame* in_ = nullptr;
  msgs::RangeFrame* out_ = nullptr;
  msgs::PointCloud* cloud_ = nullptr;
  std::size_t tile_count_ = 0;
  std::atomic<std::size_t> next_tile_{0};
  std::vector<std::array<std::uint32_t, 12>> tile_counts_;  // statuses + valid points per tile

  // Worker pool: generation_ bumps per frame; each worker runs tiles, then counts itself done.
  std::uint32_t thread_count_ = 1;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::uint64_t generation_ = 0;
  std::uint32_t busy_ = 0;
  bool stopping_ = false;
};

}  // namespace tofpipe::range
