// The file writer behind nodes/file_writer: every n-th RangeFrame (with its PointCloud when a
// cloud format is asked for) becomes files in out_dir, written by a thread of its own so the
// receive path never waits on a disk.
//
// Receive path (the subscriber's thread; noexcept, no allocation): offer_range() / offer_cloud()
// copy a selected frame into one of `queue_depth` pre-allocated OutputFrames and hand it to the
// writer thread through a lock-free single-producer/single-consumer ring. When every buffer is in
// use the frame is dropped and counted (dropped_queue_full), never waited for.
//
// Pairing: a range frame and its cloud carry the same header.stamp_capture_ns (issue 5 header
// propagation). Whichever comes first is copied into a pending buffer; the other completes it.
// A selected range frame whose cloud has not come when the next range frame arrives is written
// without a cloud (clouds_missing).
//
// Files, for stem = <out_dir>/<camera>_<sequence, 6 digits>: _depth.exr, _depth.png,
// _amplitude.png, _points.pcd, _points.ply (docs/outputs.md).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "tofpipe/msgs/point_cloud.hpp"
#include "tofpipe/msgs/range_frame.hpp"
#include "tofpipe/outputs/output_formats.hpp"
#include "tofpipe/outputs/output_frame.hpp"

namespace tofpipe::outputs {

struct FileWriterOptions {
  std::string out_dir = "tofpipe_out";  ///< created (with parents) if missing
  std::string camera = "camera0";       ///< the file names' prefix
  OutputFormats formats = parse_output_formats("exr,png,pcd");
  std::uint64_t every_n = 30;    ///< write range frames 0, n, 2n, ... of those received
  std::uint32_t decimation = 2;  ///< point clouds: every k-th pixel in x and y
  float depth_range_m = 0.0F;    ///< depth PNG colour range [0, this] [m]; 0 = auto
  float amplitude_range = 0.0F;  ///< amplitude PNG range [0, this] [a.u.]; 0 = auto
  std::size_t queue_depth = 3;   ///< pre-allocated frame buffers (~28 MB each)
};

/// Percentiles of the automatic PNG colour range (docs/outputs.md).
inline constexpr float kAutoRangeLowPercent = 2.0F;
inline constexpr float kAutoRangeHighPercent = 98.0F;

struct FileWriterCounters {
  std::uint64_t ranges_offered = 0;   ///< offer_range() calls
  std::uint64_t frames_selected = 0;  ///< range frames picked by every_n
  std::uint64_t frames_written = 0;   ///< frames whose files were all written
  std::uint64_t files_written = 0;
  std::uint64_t dropped_queue_full = 0;  ///< selected frames lost: no free buffer
  std::uint64_t rejected = 0;            ///< messages with a size beyond msgs::Limits or mismatched
  std::uint64_t clouds_missing = 0;      ///< selected frames written without their cloud
  std::uint64_t write_errors = 0;        ///< files that failed (logged through on_event)
};

/// What the writer thread reports: kind "files" (paths of a frame's files, for the first frames
/// written) or "error" (a file that could not be written; the first ones only).
using FileWriterEvent = std::function<void(std::string_view kind, const std::string& text)>;

class FrameFileWriter {
 public:
  /// Setup: validates the options (std::invalid_argument naming the option and value), creates
  /// out_dir and checks it is writable (std::runtime_error: "out_dir '<dir>': <why>"), allocates
  /// the buffers and starts the writer thread. `on_event` runs on the writer thread.
  FrameFileWriter(FileWriterOptions options, FileWriterEvent on_event = {});
  /// Writes what is queued, then stops the thread.
  ~FrameFileWriter();
  FrameFileWriter(const FrameFileWriter&) = delete;
  FrameFileWriter& operator=(const FrameFileWriter&) = delete;

  // ---- receive path: one thread, noexcept, no allocation ----
  void offer_range(const msgs::RangeFrame& frame) noexcept;
  void offer_cloud(const msgs::PointCloud& cloud) noexcept;
  /// True while a selected range frame waits for its cloud (the node then takes clouds before
  /// the next range frame, so the pair is not broken by a frame that overtakes).
  bool awaiting_cloud() const noexcept { return pending_ != nullptr && pending_->has_range; }
  /// Gives up on the awaited cloud: the frame is written without one (clouds_missing).
  void abandon_cloud() noexcept;

  /// Blocks until everything handed to the writer thread so far is written (tests, shutdown).
  void flush();
  FileWriterCounters counters() const noexcept;
  const FileWriterOptions& options() const noexcept { return options_; }
  /// "<out_dir>/<camera>_<sequence, zero-padded to 6 digits>"
  std::string file_stem(std::uint64_t sequence) const;
  /// The paths of the files written for `sequence` with the configured formats.
  std::vector<std::string> file_paths(std::uint64_t sequence) const;

 private:
  /// Single-producer/single-consumer ring of buffer indices (lock-free).
  class IndexRing {
   public:
    explicit IndexRing(std::size_t capacity) : slots_(capacity + 1) {}
    bool push(std::uint32_t index) noexcept;
    bool pop(std::uint32_t& index) noexcept;

   private:
    std::vector<std::uint32_t> slots_;
    std::atomic<std::size_t> head_{0};  // next to pop (consumer)
    std::atomic<std::size_t> tail_{0};  // next to push (producer)
  };

  bool next_range_selected() const noexcept;
  OutputFrame* acquire() noexcept;
  void submit(OutputFrame* frame) noexcept;
  void release(OutputFrame* frame) noexcept;
  std::uint32_t index_of(const OutputFrame* frame) const noexcept;
  void writer_loop();
  void write_files(OutputFrame& frame);

  FileWriterOptions options_;
  FileWriterEvent on_event_;
  std::vector<std::unique_ptr<OutputFrame>> buffers_;
  IndexRing free_;  // writer thread → receive thread (buffers written)
  IndexRing full_;  // receive thread → writer thread (buffers to write)
  // Receive thread only: buffers it acquired and gave back unused (each ring keeps one producer
  // and one consumer); reserved for every buffer, so push_back never allocates.
  std::vector<std::uint32_t> spare_;
  OutputFrame* pending_ = nullptr;  // receive thread only

  // receive-thread counters (atomics: counters() reads them from any thread)
  std::atomic<std::uint64_t> ranges_offered_{0};
  std::atomic<std::uint64_t> frames_selected_{0};
  std::atomic<std::uint64_t> dropped_queue_full_{0};
  std::atomic<std::uint64_t> rejected_{0};
  std::atomic<std::uint64_t> clouds_missing_{0};
  // writer-thread counters
  std::atomic<std::uint64_t> frames_written_{0};
  std::atomic<std::uint64_t> files_written_{0};
  std::atomic<std::uint64_t> write_errors_{0};

  std::atomic<std::uint64_t> handed_over_{0};  // frames given to the writer thread
  std::atomic<std::uint64_t> submitted_{0};    // the writer's wake-up word (+1 per hand-over, stop)
  std::atomic<std::uint64_t> completed_{0};    // frames the writer finished (flush waits on it)
  std::atomic<bool> stop_{false};
  std::vector<float> scratch_;  // writer thread: percentile scratch
  std::thread thread_;
};

}  // namespace tofpipe::outputs
