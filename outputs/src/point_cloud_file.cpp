// The only file of tofpipe that includes PCL (and, through it, Eigen). It writes through
// pcl::PCLPointCloud2 — PCL's untyped cloud — so the fields (x, y, z, intensity, confidence) are
// ours without registering a point type, and the writers called are the non-template ones
// compiled into libpcl_io (this file compiles in a few seconds; docs/outputs.md).
#include "tofpipe/outputs/point_cloud_file.hpp"

#include <array>
#include <cstring>
#include <stdexcept>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

namespace tofpipe::outputs {
namespace {

constexpr std::array<const char*, 5> kFieldNames = {"x", "y", "z", "intensity", "confidence"};

}  // namespace

std::pair<std::uint32_t, std::uint32_t> decimated_size(std::uint32_t width, std::uint32_t height,
                                                       std::uint32_t decimation) noexcept {
  const std::uint32_t k = decimation == 0 ? 1 : decimation;
  return {(width + k - 1) / k, (height + k - 1) / k};
}

void write_point_cloud(const std::string& path, const OutputFrame& frame, std::uint32_t decimation,
                       CloudFileFormat format) {
  if (!frame.has_cloud || frame.pixels() == 0) {
    throw std::invalid_argument("write_point_cloud " + path + ": the frame holds no point cloud");
  }
  if (decimation == 0) {
    throw std::invalid_argument("write_point_cloud " + path + ": decimation must be >= 1");
  }
  const auto [out_width, out_height] = decimated_size(frame.width, frame.height, decimation);

  pcl::PCLPointCloud2 cloud;
  cloud.width = out_width;
  cloud.height = out_height;
  cloud.is_bigendian = false;
  cloud.is_dense = true;  // no NaN: an invalid pixel is (0, 0, 0) with confidence 0
  constexpr std::uint32_t kFloat = sizeof(float);
  for (std::size_t f = 0; f < kFieldNames.size(); ++f) {
    pcl::PCLPointField field;
    field.name = kFieldNames[f];
    field.offset = static_cast<std::uint32_t>(f * kFloat);
    field.datatype = pcl::PCLPointField::FLOAT32;
    field.count = 1;
    cloud.fields.push_back(field);
  }
  cloud.point_step = static_cast<std::uint32_t>(kFieldNames.size() * kFloat);
  cloud.row_step = cloud.point_step * out_width;
  cloud.data.resize(static_cast<std::size_t>(cloud.row_step) * out_height);

  std::uint8_t* out = cloud.data.data();
  for (std::uint32_t v = 0; v < frame.height; v += decimation) {
    for (std::uint32_t u = 0; u < frame.width; u += decimation) {
      const std::size_t i = static_cast<std::size_t>(v) * frame.width + u;
      const std::array<float, 5> point = {frame.x[i], frame.y[i], frame.z[i], frame.intensity[i],
                                          frame.cloud_confidence[i]};
      std::memcpy(out, point.data(), sizeof(point));
      out += sizeof(point);
    }
  }

  int result = 0;
  try {
    if (format == CloudFileFormat::pcd) {
      pcl::PCDWriter writer;
      result = writer.writeBinary(path, cloud);
    } else {
      pcl::PLYWriter writer;
      result = writer.writeBinary(path, cloud);
    }
  } catch (const std::exception& e) {  // pcl::IOException derives from std::runtime_error
    throw std::runtime_error(path + ": cannot write point cloud: " + e.what());
  }
  if (result != 0) {
    throw std::runtime_error(path + ": cannot write point cloud (PCL writer returned " +
                             std::to_string(result) + ")");
  }
}

}  // namespace tofpipe::outputs
