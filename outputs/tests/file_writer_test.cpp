// FrameFileWriter end to end without transport: every_n selection, range/cloud pairing in either
// order, the files it names exist and read back, drops when every buffer is busy, clear errors
// for a bad out_dir or option, and NaN-free files from garbage frames.
#include "tofpipe/outputs/file_writer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_frames.hpp"
#include "tofpipe/sim/exr_image.hpp"

namespace tofpipe::outputs {
namespace {

namespace fs = std::filesystem;
using testing::make_cloud;
using testing::make_range;

fs::path temp_dir(const char* name) {
  const fs::path dir = fs::temp_directory_path() / ("tofpipe_outputs_" + std::string(name));
  fs::remove_all(dir);
  return dir;  // the writer creates it
}

FileWriterOptions options_for(const fs::path& dir, const std::string& formats,
                              std::uint64_t every_n) {
  FileWriterOptions o;
  o.out_dir = dir.string();
  o.camera = "tof0";
  o.formats = parse_output_formats(formats);
  o.every_n = every_n;
  return o;
}

struct EventLog {
  std::mutex mutex;
  std::vector<std::pair<std::string, std::string>> events;
  FileWriterEvent callback() {
    return [this](std::string_view kind, const std::string& text) {
      std::lock_guard lock(mutex);
      events.emplace_back(std::string(kind), text);
    };
  }
};

TEST(FrameFileWriter, WritesEveryNthFrameWithAllFormatsThatReadBack) {
  const fs::path dir = temp_dir("writer_all");
  EventLog log;
  FrameFileWriter writer(options_for(dir, "exr,png,pcd,ply", 3), log.callback());
  ASSERT_TRUE(fs::is_directory(dir));
  const std::uint32_t w = 24;
  const std::uint32_t h = 16;
  for (std::uint64_t seq = 10; seq < 17; ++seq) {  // 7 frames: the 1st, 4th and 7th are written
    const std::uint64_t stamp = 1000 + seq;
    const auto range = make_range(w, h, seq, stamp);
    const auto cloud = make_cloud(w, h, stamp);
    if (seq % 2 == 0) {  // both orders of arrival
      writer.offer_range(*range);
      writer.offer_cloud(*cloud);
    } else {
      writer.offer_cloud(*cloud);
      writer.offer_range(*range);
    }
  }
  writer.flush();
  const FileWriterCounters c = writer.counters();
  EXPECT_EQ(c.ranges_offered, 7U);
  EXPECT_EQ(c.frames_selected, 3U);
  EXPECT_EQ(c.frames_written, 3U);
  EXPECT_EQ(c.files_written, 15U);  // 5 files per frame
  EXPECT_EQ(c.dropped_queue_full, 0U);
  EXPECT_EQ(c.clouds_missing, 0U);
  EXPECT_EQ(c.write_errors, 0U);

  for (const std::uint64_t seq : {10U, 13U, 16U}) {
    for (const std::string& path : writer.file_paths(seq)) {
      EXPECT_TRUE(fs::exists(path)) << path;
    }
  }
  for (const std::uint64_t seq : {11U, 12U, 14U, 15U}) {
    EXPECT_FALSE(fs::exists(writer.file_stem(seq) + "_depth.exr")) << seq;
  }
  EXPECT_EQ(writer.file_stem(13), (dir / "tof0_000013").string());

  // Read back the frame of sequence 13 (cloud came first).
  const std::string stem = writer.file_stem(13);
  const sim::ExrImage exr = sim::read_exr(stem + "_depth.exr");
  EXPECT_EQ(exr.width, w);
  EXPECT_EQ(exr.channel("range", stem)[5 * w + 7], testing::pattern_range(7, 5));
  const cv::Mat depth = cv::imread(stem + "_depth.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(depth.empty());
  EXPECT_EQ(depth.cols, static_cast<int>(w));
  EXPECT_EQ(depth.rows, static_cast<int>(h));
  const cv::Mat amplitude = cv::imread(stem + "_amplitude.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(amplitude.empty());
  pcl::PointCloud<pcl::PointXYZI> points;
  ASSERT_EQ(pcl::io::loadPCDFile(stem + "_points.pcd", points), 0);
  EXPECT_EQ(points.width, 12U);  // default decimation 2
  EXPECT_EQ(points.height, 8U);
  EXPECT_FLOAT_EQ(points.at(3, 2).x, 0.6F);  // pixel (6, 4)
  EXPECT_FLOAT_EQ(points.at(3, 2).z, 2.010F);

  // The first written frame's paths were reported once.
  std::lock_guard lock(log.mutex);
  ASSERT_EQ(log.events.size(), 1U);
  EXPECT_EQ(log.events[0].first, "files");
  EXPECT_NE(log.events[0].second.find(writer.file_stem(10) + "_points.ply"), std::string::npos);
}

TEST(FrameFileWriter, AutoColourRangeSpansTheUsablePixels) {
  // Range 1..2 m over usable pixels, and 10 % flagged pixels at 50 m that must not stretch the
  // map (were they counted, the 98th percentile would be 50 m and 2 m a dark blue): the 2 m
  // pixel lies above the 98th percentile of the usable ones (1.98 m) and gets the warm end.
  const fs::path dir = temp_dir("writer_auto");
  FrameFileWriter writer(options_for(dir, "png", 1));
  auto range = make_range(10, 10, 0, 1);
  for (std::size_t i = 0; i < 100; ++i) range->range_m[i] = 1.0F + static_cast<float>(i) / 99.0F;
  for (std::size_t i = 40; i < 50; ++i) {
    range->range_m[i] = 50.0F;
    range->status[i] = static_cast<std::uint8_t>(core::PixelStatus::no_signal);
  }
  writer.offer_range(*range);
  writer.flush();
  const cv::Mat depth = cv::imread(writer.file_stem(0) + "_depth.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(depth.empty());
  const cv::Vec3b flagged = depth.at<cv::Vec3b>(4, 5);
  EXPECT_EQ(flagged, cv::Vec3b(0, 0, 0));
  const cv::Vec3b last = depth.at<cv::Vec3b>(9, 9);  // 2 m: above the 98th percentile
  EXPECT_NEAR(last[2], 122, 1);
  EXPECT_NEAR(last[1], 4, 1);
  EXPECT_NEAR(last[0], 3, 1);
}

TEST(FrameFileWriter, WritesAFrameWhoseCloudNeverCameWithoutIt) {
  const fs::path dir = temp_dir("writer_missing_cloud");
  FrameFileWriter writer(options_for(dir, "exr,pcd", 1));
  const auto first = make_range(8, 8, 0, 100);
  const auto second = make_range(8, 8, 1, 200);
  const auto second_cloud = make_cloud(8, 8, 200);
  writer.offer_range(*first);   // its cloud is lost
  writer.offer_range(*second);  // → the first is written without one
  writer.offer_cloud(*second_cloud);
  writer.flush();
  const FileWriterCounters c = writer.counters();
  EXPECT_EQ(c.frames_written, 2U);
  EXPECT_EQ(c.clouds_missing, 1U);
  EXPECT_TRUE(fs::exists(writer.file_stem(0) + "_depth.exr"));
  EXPECT_FALSE(fs::exists(writer.file_stem(0) + "_points.pcd"));
  EXPECT_TRUE(fs::exists(writer.file_stem(1) + "_points.pcd"));
}

TEST(FrameFileWriter, AwaitsTheCloudOfASelectedFrameUntilAbandoned) {
  const fs::path dir = temp_dir("writer_abandon");
  FrameFileWriter writer(options_for(dir, "exr,pcd", 2));
  const auto range = make_range(8, 8, 4, 100);
  EXPECT_FALSE(writer.awaiting_cloud());
  writer.offer_range(*range);
  EXPECT_TRUE(writer.awaiting_cloud());
  const auto old_cloud = make_cloud(8, 8, 50);  // an older capture's cloud: not this frame's
  writer.offer_cloud(*old_cloud);
  EXPECT_TRUE(writer.awaiting_cloud());
  writer.abandon_cloud();
  EXPECT_FALSE(writer.awaiting_cloud());
  const auto unselected = make_range(8, 8, 5, 200);  // every_n = 2: not written
  writer.offer_range(*unselected);
  EXPECT_FALSE(writer.awaiting_cloud());
  writer.flush();
  const FileWriterCounters c = writer.counters();
  EXPECT_EQ(c.frames_written, 1U);
  EXPECT_EQ(c.clouds_missing, 1U);
  EXPECT_TRUE(fs::exists(writer.file_stem(4) + "_depth.exr"));
  EXPECT_FALSE(fs::exists(writer.file_stem(4) + "_points.pcd"));
  EXPECT_FALSE(fs::exists(writer.file_stem(5) + "_depth.exr"));
}

TEST(FrameFileWriter, DropsAndCountsWhenEveryBufferIsBusy) {
  // One buffer, full-size frames offered back to back: the writer thread is busy with the first
  // (four images and a cloud of 640 × 480) while the others arrive, so they are dropped, never
  // waited for. Every selected frame is either written or counted as dropped.
  const fs::path dir = temp_dir("writer_drops");
  FileWriterOptions o = options_for(dir, "exr,png,pcd", 1);
  o.queue_depth = 1;
  FrameFileWriter writer(o);
  const auto range = make_range(640, 480, 0, 7);
  for (std::uint64_t seq = 0; seq < 20; ++seq) {
    range->header.sequence = seq;
    writer.offer_range(*range);
  }
  writer.flush();
  const FileWriterCounters c = writer.counters();
  EXPECT_EQ(c.frames_selected, 20U);
  EXPECT_EQ(c.frames_written + c.dropped_queue_full, 20U);
  EXPECT_GE(c.dropped_queue_full, 1U);
  EXPECT_GE(c.frames_written, 1U);
}

TEST(FrameFileWriter, RejectedFramesGiveTheirBufferBackWhileTheWriterRuns) {
  // Rejected frames return their buffer on the receive side while the writer thread returns the
  // buffers it wrote: no buffer is lost or handed out twice, every good frame is accounted for.
  const fs::path dir = temp_dir("writer_recycle");
  FileWriterOptions o = options_for(dir, "exr", 1);
  o.queue_depth = 2;
  FrameFileWriter writer(o);
  auto good = make_range(64, 48, 0, 1);
  auto bad = make_range(4, 4, 0, 1);
  bad->height = 0;
  for (std::uint64_t k = 0; k < 40; ++k) {
    bad->header.sequence = 1000 + k;
    writer.offer_range(*bad);
    good->header.sequence = k;
    writer.offer_range(*good);
  }
  writer.flush();
  const FileWriterCounters c = writer.counters();
  EXPECT_EQ(c.frames_selected, 80U);
  EXPECT_EQ(c.rejected + c.dropped_queue_full + c.frames_written, 80U);
  EXPECT_EQ(c.frames_written + c.dropped_queue_full, 40U + (40U - c.rejected));
  EXPECT_GE(c.frames_written, 2U);
  EXPECT_GE(c.rejected, 1U);  // the first bad frame finds a free buffer
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, c.frames_written);
}

TEST(FrameFileWriter, BadOutDirIsAClearError) {
  const fs::path dir = temp_dir("writer_bad_dir");
  fs::create_directories(dir);
  const fs::path file = dir / "a_file";
  {
    std::FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fclose(f);
  }
  for (const fs::path& bad : {file, file / "sub", fs::path("/proc/tofpipe_out")}) {
    try {
      FrameFileWriter writer(options_for(bad, "exr", 1));
      FAIL() << "accepted out_dir " << bad;
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("out_dir '" + bad.string() + "'"), std::string::npos) << what;
    }
  }
}

TEST(FrameFileWriter, BadOptionsNameTheOption) {
  const fs::path dir = temp_dir("writer_bad_options");
  auto expect_error = [&](FileWriterOptions o, const std::string& needle) {
    try {
      FrameFileWriter writer(std::move(o));
      FAIL() << "accepted: " << needle;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  FileWriterOptions o = options_for(dir, "exr", 1);
  o.every_n = 0;
  expect_error(o, "every_n");
  o = options_for(dir, "exr", 1);
  o.decimation = 0;
  expect_error(o, "decimation");
  o = options_for(dir, "exr", 1);
  o.depth_range_m = -1.0F;
  expect_error(o, "depth_range_m");
  o = options_for(dir, "exr", 1);
  o.camera = "a/b";
  expect_error(o, "camera");
}

TEST(FrameFileWriter, GarbageFramesGiveNaNFreeFilesOrAreRejected) {
  const fs::path dir = temp_dir("writer_garbage");
  FrameFileWriter writer(options_for(dir, "exr,png,pcd", 1));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  auto range = make_range(16, 16, 0, 55);
  auto cloud = make_cloud(16, 16, 55);
  for (std::size_t i = 0; i < 256; ++i) {
    if (i % 3 == 0) range->range_m[i] = nan;
    if (i % 5 == 0) range->amplitude[i] = inf;
    if (i % 7 == 0) range->confidence[i] = -inf;
    range->status[i] = static_cast<std::uint8_t>(i);  // every byte value, most of them invalid
    if (i % 2 == 0) cloud->y[i] = nan;
    if (i % 11 == 0) cloud->intensity[i] = nan;
  }
  writer.offer_range(*range);
  writer.offer_cloud(*cloud);
  // Sizes beyond the limits are rejected, not written.
  auto huge = make_range(4, 4, 1, 56);
  huge->width = 100000;
  writer.offer_range(*huge);
  writer.flush();
  const FileWriterCounters c = writer.counters();
  EXPECT_EQ(c.frames_written, 1U);
  EXPECT_EQ(c.rejected, 1U);
  EXPECT_EQ(c.write_errors, 0U);

  const sim::ExrImage exr = sim::read_exr(writer.file_stem(0) + "_depth.exr");
  for (const auto& [name, values] : exr.channels) {
    for (const float v : values) ASSERT_TRUE(std::isfinite(v)) << name;
  }
  pcl::PointCloud<pcl::PointXYZI> points;
  ASSERT_EQ(pcl::io::loadPCDFile(writer.file_stem(0) + "_points.pcd", points), 0);
  for (const auto& p : points) {
    ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
                std::isfinite(p.intensity));
  }
  EXPECT_FALSE(cv::imread(writer.file_stem(0) + "_depth.png").empty());
}

}  // namespace
}  // namespace tofpipe::outputs
