// PCD and PLY files read back with PCL's own readers: organised size after decimation, field
// names, a known point, no NaN; the PCD also loads as pcl::PointCloud<pcl::PointXYZI>.
#include "tofpipe/outputs/point_cloud_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include "test_frames.hpp"

namespace tofpipe::outputs {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const char* name) {
  const fs::path dir = fs::temp_directory_path() / ("tofpipe_outputs_" + std::string(name));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

OutputFrame frame_with_cloud(std::uint32_t width, std::uint32_t height) {
  OutputFrame frame;
  const auto range = testing::make_range(width, height, 3, 99);
  const auto cloud = testing::make_cloud(width, height, 99);
  EXPECT_TRUE(frame.copy_range(*range));
  EXPECT_TRUE(frame.copy_cloud(*cloud));
  return frame;
}

/// Field `name` of point `index` of a PCLPointCloud2 (FLOAT32 fields only).
float field_value(const pcl::PCLPointCloud2& cloud, std::size_t index, const std::string& name) {
  for (const auto& field : cloud.fields) {
    if (field.name != name) continue;
    EXPECT_EQ(field.datatype, pcl::PCLPointField::FLOAT32) << name;
    float value = 0.0F;
    std::memcpy(&value, cloud.data.data() + index * cloud.point_step + field.offset, sizeof(float));
    return value;
  }
  ADD_FAILURE() << "no field " << name;
  return std::numeric_limits<float>::quiet_NaN();
}

TEST(DecimatedSize, RoundsUp) {
  EXPECT_EQ(decimated_size(320, 240, 1), std::make_pair(320U, 240U));
  EXPECT_EQ(decimated_size(320, 240, 2), std::make_pair(160U, 120U));
  EXPECT_EQ(decimated_size(320, 240, 3), std::make_pair(107U, 80U));
  EXPECT_EQ(decimated_size(7, 5, 4), std::make_pair(2U, 2U));
  EXPECT_EQ(decimated_size(7, 5, 0), std::make_pair(7U, 5U));
}

TEST(PointCloudFile, PcdReadsBackOrganisedDecimatedWithAKnownPoint) {
  const fs::path dir = temp_dir("pcd");
  const OutputFrame frame = frame_with_cloud(32, 24);
  const std::string path = (dir / "points.pcd").string();
  write_point_cloud(path, frame, 3, CloudFileFormat::pcd);

  pcl::PCLPointCloud2 cloud;
  ASSERT_EQ(pcl::io::loadPCDFile(path, cloud), 0) << path;
  EXPECT_EQ(cloud.width, 11U);  // ⌈32/3⌉
  EXPECT_EQ(cloud.height, 8U);  // ⌈24/3⌉
  ASSERT_EQ(cloud.data.size(), std::size_t{11} * 8 * cloud.point_step);
  // Point (col 4, row 2) of the decimated cloud is pixel (u, v) = (12, 6).
  const std::size_t k = 2 * 11 + 4;
  EXPECT_FLOAT_EQ(field_value(cloud, k, "x"), 1.2F);
  EXPECT_FLOAT_EQ(field_value(cloud, k, "y"), 1.2F);
  EXPECT_FLOAT_EQ(field_value(cloud, k, "z"), 2.018F);
  EXPECT_FLOAT_EQ(field_value(cloud, k, "intensity"), 18.0F);
  EXPECT_FLOAT_EQ(field_value(cloud, k, "confidence"), 0.25F);

  // The same file as PCL's stock point type (x, y, z, intensity; confidence ignored).
  pcl::PointCloud<pcl::PointXYZI> typed;
  ASSERT_EQ(pcl::io::loadPCDFile(path, typed), 0);
  EXPECT_EQ(typed.size(), 88U);
  EXPECT_TRUE(typed.isOrganized());
  EXPECT_FLOAT_EQ(typed.at(4, 2).z, 2.018F);
  EXPECT_FLOAT_EQ(typed.at(4, 2).intensity, 18.0F);
  for (const auto& p : typed) {
    EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  }
}

TEST(PointCloudFile, DecimationOneKeepsEveryPixel) {
  const fs::path dir = temp_dir("pcd_full");
  const OutputFrame frame = frame_with_cloud(10, 6);
  const std::string path = (dir / "points.pcd").string();
  write_point_cloud(path, frame, 1, CloudFileFormat::pcd);
  pcl::PointCloud<pcl::PointXYZI> typed;
  ASSERT_EQ(pcl::io::loadPCDFile(path, typed), 0);
  EXPECT_EQ(typed.width, 10U);
  EXPECT_EQ(typed.height, 6U);
  EXPECT_FLOAT_EQ(typed.at(9, 5).x, 0.9F);
  EXPECT_FLOAT_EQ(typed.at(9, 5).y, 1.0F);
}

TEST(PointCloudFile, PlyReadsBackWithAllFields) {
  const fs::path dir = temp_dir("ply");
  const OutputFrame frame = frame_with_cloud(16, 12);
  const std::string path = (dir / "points.ply").string();
  write_point_cloud(path, frame, 2, CloudFileFormat::ply);
  pcl::PCLPointCloud2 cloud;
  ASSERT_EQ(pcl::io::loadPLYFile(path, cloud), 0) << path;
  ASSERT_EQ(static_cast<std::size_t>(cloud.width) * cloud.height, 8U * 6U);
  // Pixel (u, v) = (6, 4) is point (3, 2) of the 8-wide decimated grid.
  const std::size_t k = 2 * 8 + 3;
  EXPECT_FLOAT_EQ(field_value(cloud, k, "x"), 0.6F);
  EXPECT_FLOAT_EQ(field_value(cloud, k, "y"), 0.8F);
  EXPECT_FLOAT_EQ(field_value(cloud, k, "z"), 2.010F);
  EXPECT_FLOAT_EQ(field_value(cloud, k, "intensity"), 10.0F);
  EXPECT_FLOAT_EQ(field_value(cloud, k, "confidence"), 0.25F);
}

TEST(PointCloudFile, GarbageGivesZerosNotNaN) {
  const fs::path dir = temp_dir("pcd_garbage");
  OutputFrame frame;
  const auto range = testing::make_range(8, 8, 1, 5);
  auto cloud = testing::make_cloud(8, 8, 5);
  for (std::size_t i = 0; i < 64; i += 2) {
    cloud->x[i] = std::numeric_limits<float>::quiet_NaN();
    cloud->confidence[i + 1] = std::numeric_limits<float>::infinity();
    cloud->intensity[i + 1] = -std::numeric_limits<float>::infinity();
  }
  ASSERT_TRUE(frame.copy_range(*range));
  ASSERT_TRUE(frame.copy_cloud(*cloud));
  const std::string path = (dir / "garbage.pcd").string();
  write_point_cloud(path, frame, 1, CloudFileFormat::pcd);
  pcl::PCLPointCloud2 read;
  ASSERT_EQ(pcl::io::loadPCDFile(path, read), 0);
  ASSERT_EQ(read.width * read.height, 64U);
  for (std::size_t i = 0; i < 64; ++i) {
    for (const char* name : {"x", "y", "z", "intensity", "confidence"}) {
      EXPECT_TRUE(std::isfinite(field_value(read, i, name))) << name << " " << i;
    }
  }
  EXPECT_EQ(field_value(read, 0, "z"), 0.0F);  // invalid point at the origin
  EXPECT_EQ(field_value(read, 0, "confidence"), 0.0F);
  EXPECT_EQ(field_value(read, 1, "confidence"), 0.0F);  // +inf is not a confidence
}

TEST(PointCloudFile, RefusesAFrameWithoutCloudAndNamesAnUnwritablePath) {
  OutputFrame frame;
  const auto range = testing::make_range(4, 4, 1, 1);
  ASSERT_TRUE(frame.copy_range(*range));
  EXPECT_THROW(write_point_cloud("/tmp/x.pcd", frame, 1, CloudFileFormat::pcd),
               std::invalid_argument);
  const auto cloud = testing::make_cloud(4, 4, 1);
  ASSERT_TRUE(frame.copy_cloud(*cloud));
  EXPECT_THROW(write_point_cloud("/tmp/x.pcd", frame, 0, CloudFileFormat::pcd),
               std::invalid_argument);
  try {
    write_point_cloud("/nonexistent_dir_tofpipe/x.pcd", frame, 1, CloudFileFormat::pcd);
    FAIL() << "wrote into a missing directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_tofpipe/x.pcd"), std::string::npos);
  }
}

}  // namespace
}  // namespace tofpipe::outputs
