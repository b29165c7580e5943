#include "tofpipe/outputs/file_writer.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <span>
#include <stdexcept>

#include <unistd.h>

#include "tofpipe/msgs/limits.hpp"
#include "tofpipe/outputs/colour_png.hpp"
#include "tofpipe/outputs/depth_exr.hpp"
#include "tofpipe/outputs/point_cloud_file.hpp"

namespace tofpipe::outputs {
namespace {

namespace fs = std::filesystem;

/// Frames whose file paths are reported through on_event ("files"), and errors reported before
/// the rest are only counted.
constexpr std::uint64_t kReportedFrames = 1;
constexpr std::uint64_t kReportedErrors = 5;

void validate(const FileWriterOptions& o) {
  if (o.out_dir.empty()) throw std::invalid_argument("file writer: out_dir is empty");
  if (o.camera.empty()) throw std::invalid_argument("file writer: camera is empty");
  for (const char c : o.camera) {
    if (c == '/' || c == '\0') {
      throw std::invalid_argument("file writer: camera '" + o.camera +
                                  "' cannot be part of a file name");
    }
  }
  if (!o.formats.any()) throw std::invalid_argument("file writer: formats: none given");
  if (o.every_n == 0) throw std::invalid_argument("file writer: every_n must be >= 1 (got 0)");
  if (o.decimation == 0 || o.decimation > 64) {
    throw std::invalid_argument("file writer: decimation must be in [1, 64] (got " +
                                std::to_string(o.decimation) + ")");
  }
  if (!(std::isfinite(o.depth_range_m) && o.depth_range_m >= 0.0F)) {
    throw std::invalid_argument("file writer: depth_range_m must be >= 0 (0 = auto), got " +
                                std::to_string(o.depth_range_m));
  }
  if (!(std::isfinite(o.amplitude_range) && o.amplitude_range >= 0.0F)) {
    throw std::invalid_argument("file writer: amplitude_range must be >= 0 (0 = auto), got " +
                                std::to_string(o.amplitude_range));
  }
  if (o.queue_depth == 0 || o.queue_depth > 64) {
    throw std::invalid_argument("file writer: queue_depth must be in [1, 64] (got " +
                                std::to_string(o.queue_depth) + ")");
  }
}

/// Creates `dir` and proves it writable by creating and removing a probe file.
void prepare_out_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("out_dir '" + dir + "': cannot create it: " + ec.message());
  if (!fs::is_directory(dir, ec)) {
    throw std::runtime_error("out_dir '" + dir + "': exists but is not a directory");
  }
  const fs::path probe = fs::path(dir) / (".tofpipe_write_probe_" + std::to_string(::getpid()));
  {
    std::ofstream out(probe);
    if (!out) {
      throw std::runtime_error("out_dir '" + dir + "': not writable: " + std::strerror(errno));
    }
  }
  fs::remove(probe, ec);
}

}  // namespace

// ---- IndexRing ---------------------------------------------------------------------------------

bool FrameFileWriter::IndexRing::push(std::uint32_t index) noexcept {
  const std::size_t tail = tail_.load(std::memory_order_relaxed);
  const std::size_t next = (tail + 1) % slots_.size();
  if (next == head_.load(std::memory_order_acquire)) return false;  // full
  slots_[tail] = index;
  tail_.store(next, std::memory_order_release);
  return true;
}

bool FrameFileWriter::IndexRing::pop(std::uint32_t& index) noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  if (head == tail_.load(std::memory_order_acquire)) return false;  // empty
  index = slots_[head];
  head_.store((head + 1) % slots_.size(), std::memory_order_release);
  return true;
}

// ---- setup / teardown --------------------------------------------------------------------------

FrameFileWriter::FrameFileWriter(FileWriterOptions options, FileWriterEvent on_event)
    : options_((validate(options), std::move(options))),
      on_event_(std::move(on_event)),
      free_(options_.queue_depth),
      full_(options_.queue_depth) {
  prepare_out_dir(options_.out_dir);
  buffers_.reserve(options_.queue_depth);
  spare_.reserve(options_.queue_depth);
  for (std::size_t i = 0; i < options_.queue_depth; ++i) {
    buffers_.push_back(std::make_unique<OutputFrame>());
    free_.push(static_cast<std::uint32_t>(i));
  }
  scratch_.reserve(msgs::Limits::MAX_PIXELS);
  thread_ = std::thread([this] { writer_loop(); });
}

FrameFileWriter::~FrameFileWriter() {
  if (pending_ != nullptr) {
    // A frame still waiting for its cloud: write what there is.
    if (pending_->has_range) {
      clouds_missing_.fetch_add(1, std::memory_order_relaxed);
      submit(pending_);
    } else {
      release(pending_);
    }
    pending_ = nullptr;
  }
  stop_.store(true, std::memory_order_release);
  submitted_.fetch_add(1, std::memory_order_release);  // wake the writer
  submitted_.notify_all();
  if (thread_.joinable()) thread_.join();
}

// ---- receive path ------------------------------------------------------------------------------

bool FrameFileWriter::next_range_selected() const noexcept {
  return ranges_offered_.load(std::memory_order_relaxed) % options_.every_n == 0;
}

OutputFrame* FrameFileWriter::acquire() noexcept {
  std::uint32_t index = 0;
  if (!spare_.empty()) {
    index = spare_.back();
    spare_.pop_back();
  } else if (!free_.pop(index)) {
    return nullptr;
  }
  OutputFrame* frame = buffers_[index].get();
  frame->clear();
  return frame;
}

std::uint32_t FrameFileWriter::index_of(const OutputFrame* frame) const noexcept {
  for (std::uint32_t i = 0; i < buffers_.size(); ++i) {
    if (buffers_[i].get() == frame) return i;
  }
  return 0;  // unreachable: every frame handled here came from buffers_
}

void FrameFileWriter::submit(OutputFrame* frame) noexcept {
  full_.push(index_of(frame));  // cannot fail: the ring holds every buffer
  handed_over_.fetch_add(1, std::memory_order_release);
  submitted_.fetch_add(1, std::memory_order_release);
  submitted_.notify_one();
}

void FrameFileWriter::release(OutputFrame* frame) noexcept {
  frame->clear();
  // Not free_: the writer thread is that ring's only producer. Capacity is reserved for every
  // buffer, so this never allocates.
  spare_.push_back(index_of(frame));
}

void FrameFileWriter::offer_range(const msgs::RangeFrame& frame) noexcept {
  const bool selected = next_range_selected();
  ranges_offered_.fetch_add(1, std::memory_order_relaxed);
  const bool wants_cloud = options_.formats.needs_cloud();

  if (pending_ != nullptr && pending_->has_range) {
    // The previous selected frame's cloud never came: write it without one.
    clouds_missing_.fetch_add(1, std::memory_order_relaxed);
    submit(pending_);
    pending_ = nullptr;
  }
  if (!selected) {
    if (pending_ != nullptr && pending_->stamp_capture_ns <= frame.header.stamp_capture_ns) {
      release(pending_);  // an early cloud of a frame that is not written
      pending_ = nullptr;
    }
    return;
  }
  frames_selected_.fetch_add(1, std::memory_order_relaxed);

  OutputFrame* target = pending_;  // an early cloud, if any
  pending_ = nullptr;
  if (target != nullptr) {
    const bool same_frame = target->has_cloud &&
                            target->stamp_capture_ns == frame.header.stamp_capture_ns &&
                            target->width == frame.width && target->height == frame.height;
    if (!same_frame) target->clear();
  } else {
    target = acquire();
    if (target == nullptr) {
      dropped_queue_full_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
  }
  const bool had_cloud = target->has_cloud;
  if (!target->copy_range(frame)) {
    rejected_.fetch_add(1, std::memory_order_relaxed);
    release(target);
    return;
  }
  target->has_cloud = had_cloud;  // copy_range clears it; a matching early cloud stays
  if (!wants_cloud || target->has_cloud) {
    submit(target);
  } else {
    pending_ = target;  // wait for the cloud
  }
}

void FrameFileWriter::offer_cloud(const msgs::PointCloud& cloud) noexcept {
  if (!options_.formats.needs_cloud()) return;
  if (pending_ != nullptr && pending_->has_range) {
    if (pending_->stamp_capture_ns == cloud.header.stamp_capture_ns) {
      if (!pending_->copy_cloud(cloud)) {
        rejected_.fetch_add(1, std::memory_order_relaxed);
        clouds_missing_.fetch_add(1, std::memory_order_relaxed);
      }
      submit(pending_);
      pending_ = nullptr;
      return;
    }
    if (cloud.header.stamp_capture_ns < pending_->stamp_capture_ns) return;  // an older cloud
    // A newer cloud: the pending frame's own is lost.
    clouds_missing_.fetch_add(1, std::memory_order_relaxed);
    submit(pending_);
    pending_ = nullptr;
  }
  // The cloud came before its range frame: keep it only if that frame will be written.
  if (!next_range_selected()) return;
  OutputFrame* target = pending_;
  if (target == nullptr) {
    target = acquire();
    if (target == nullptr) return;  // counted as a drop when the range frame comes
  } else {
    target->clear();  // an older early cloud, replaced
  }
  pending_ = target;
  if (!target->copy_cloud(cloud)) {
    rejected_.fetch_add(1, std::memory_order_relaxed);
    release(target);
    pending_ = nullptr;
  }
}

void FrameFileWriter::abandon_cloud() noexcept {
  if (!awaiting_cloud()) return;
  clouds_missing_.fetch_add(1, std::memory_order_relaxed);
  submit(pending_);
  pending_ = nullptr;
}

// ---- writer thread -----------------------------------------------------------------------------

void FrameFileWriter::flush() {
  const std::uint64_t target = handed_over_.load(std::memory_order_acquire);
  while (true) {
    const std::uint64_t done = completed_.load(std::memory_order_acquire);
    if (done >= target) return;
    completed_.wait(done, std::memory_order_acquire);
  }
}

FileWriterCounters FrameFileWriter::counters() const noexcept {
  FileWriterCounters c;
  c.ranges_offered = ranges_offered_.load(std::memory_order_relaxed);
  c.frames_selected = frames_selected_.load(std::memory_order_relaxed);
  c.frames_written = frames_written_.load(std::memory_order_relaxed);
  c.files_written = files_written_.load(std::memory_order_relaxed);
  c.dropped_queue_full = dropped_queue_full_.load(std::memory_order_relaxed);
  c.rejected = rejected_.load(std::memory_order_relaxed);
  c.clouds_missing = clouds_missing_.load(std::memory_order_relaxed);
  c.write_errors = write_errors_.load(std::memory_order_relaxed);
  return c;
}

std::string FrameFileWriter::file_stem(std::uint64_t sequence) const {
  char number[32];
  std::snprintf(number, sizeof(number), "%06llu", static_cast<unsigned long long>(sequence));
  return (fs::path(options_.out_dir) / (options_.camera + "_" + number)).string();
}

std::vector<std::string> FrameFileWriter::file_paths(std::uint64_t sequence) const {
  const std::string stem = file_stem(sequence);
  std::vector<std::string> paths;
  if (options_.formats.exr) paths.push_back(stem + "_depth.exr");
  if (options_.formats.png) {
    paths.push_back(stem + "_depth.png");
    paths.push_back(stem + "_amplitude.png");
  }
  if (options_.formats.pcd) paths.push_back(stem + "_points.pcd");
  if (options_.formats.ply) paths.push_back(stem + "_points.ply");
  return paths;
}

void FrameFileWriter::writer_loop() {
  while (true) {
    const std::uint64_t seen = submitted_.load(std::memory_order_acquire);
    std::uint32_t index = 0;
    if (full_.pop(index)) {
      OutputFrame& frame = *buffers_[index];
      write_files(frame);
      frame.clear();
      free_.push(index);
      completed_.fetch_add(1, std::memory_order_release);
      completed_.notify_all();
      continue;
    }
    if (stop_.load(std::memory_order_acquire)) return;
    submitted_.wait(seen, std::memory_order_acquire);
  }
}

void FrameFileWriter::write_files(OutputFrame& frame) {
  const std::string stem = file_stem(frame.sequence);
  std::vector<std::string> written;
  std::uint64_t errors = 0;
  auto attempt = [&](const std::string& path, auto&& write) {
    try {
      write(path);
      written.push_back(path);
      files_written_.fetch_add(1, std::memory_order_relaxed);
    } catch (const std::exception& e) {
      ++errors;
      const std::uint64_t n = write_errors_.fetch_add(1, std::memory_order_relaxed) + 1;
      if (on_event_ && n <= kReportedErrors) {
        on_event_("error", std::string(e.what()) +
                               (n == kReportedErrors ? " (further errors only counted)" : ""));
      }
    }
  };
  const std::size_t n = frame.pixels();
  if (options_.formats.exr) {
    attempt(stem + "_depth.exr",
            [&](const std::string& p) { write_depth_exr(p, frame, options_.camera); });
  }
  if (options_.formats.png) {
    const std::span<const float> range(frame.range_m.data(), n);
    const std::span<const std::uint8_t> usable(frame.usable.data(), n);
    const std::span<const float> amplitude(frame.amplitude.data(), n);
    attempt(stem + "_depth.png", [&](const std::string& p) {
      const ColourRange colours = options_.depth_range_m > 0.0F
                                      ? ColourRange{0.0F, options_.depth_range_m}
                                      : percentile_range(range, usable, kAutoRangeLowPercent,
                                                         kAutoRangeHighPercent, scratch_);
      write_colour_png(p, range, usable, frame.width, frame.height, colours);
    });
    attempt(stem + "_amplitude.png", [&](const std::string& p) {
      const ColourRange colours = options_.amplitude_range > 0.0F
                                      ? ColourRange{0.0F, options_.amplitude_range}
                                      : percentile_range(amplitude, {}, kAutoRangeLowPercent,
                                                         kAutoRangeHighPercent, scratch_);
      write_colour_png(p, amplitude, {}, frame.width, frame.height, colours);
    });
  }
  if (frame.has_cloud) {
    if (options_.formats.pcd) {
      attempt(stem + "_points.pcd", [&](const std::string& p) {
        write_point_cloud(p, frame, options_.decimation, CloudFileFormat::pcd);
      });
    }
    if (options_.formats.ply) {
      attempt(stem + "_points.ply", [&](const std::string& p) {
        write_point_cloud(p, frame, options_.decimation, CloudFileFormat::ply);
      });
    }
  }
  if (errors == 0) {
    const std::uint64_t done = frames_written_.fetch_add(1, std::memory_order_relaxed) + 1;
    if (on_event_ && done <= kReportedFrames) {
      std::string text;
      for (const auto& path : written) text += (text.empty() ? "" : " ") + path;
      on_event_("files", text);
    }
  }
}

}  // namespace tofpipe::outputs
