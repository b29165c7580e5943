// The generated message headers: they compile (every static_assert on offsets, sizeof,
// standard layout and trivial copyability holds), the registry matches the C++ types, and the
// payloads have room for VGA at m = 8.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <tuple>

#include "tofpipe/msgs/all.hpp"
#include "tofpipe/msgs/fixed_string.hpp"

namespace tofpipe::msgs {
namespace {

template <class M>
void expect_registered() {
  const MessageTypeInfo* info = find_message_type(M::kName);
  ASSERT_NE(info, nullptr) << M::kName;
  EXPECT_EQ(info->version, M::kVersion);
  EXPECT_EQ(info->layout_hash, M::kLayoutHash);
  EXPECT_EQ(info->size, sizeof(M));
  EXPECT_EQ(info->alignment, alignof(M));
}

TEST(Msgs, RegistryMatchesEveryGeneratedType) {
  expect_registered<Header>();
  expect_registered<RawFrame>();
  expect_registered<MomentFrame>();
  expect_registered<HeterodyneFrame>();
  expect_registered<RangeFrame>();
  expect_registered<VelocityFrame>();
  expect_registered<CapturePlan>();
  expect_registered<CameraInfo>();
  expect_registered<GroundTruth>();
  expect_registered<NodeStatus>();
  expect_registered<TopicStatistics>();
  expect_registered<QuadSettings>();
  EXPECT_EQ(find_message_type("NoSuchType"), nullptr);
  EXPECT_EQ(find_message_type("Limits"), nullptr);  // constants only: not a message
}

TEST(Msgs, LayoutHashesAreDistinct) {
  std::set<std::uint64_t> hashes;
  for (const auto& info : kMessageTypes) hashes.insert(info.layout_hash);
  EXPECT_EQ(hashes.size(), kMessageTypes.size());
}

TEST(Msgs, FrameLikeMessagesStartWithTheCommonHeader) {
  for (const char* name :
       {"RawFrame", "MomentFrame", "HeterodyneFrame", "RangeFrame", "VelocityFrame", "GroundTruth",
        "CameraInfo", "CapturePlan", "NodeStatus"}) {
    const MessageTypeInfo* info = find_message_type(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_TRUE(info->has_header) << name;
  }
  EXPECT_EQ(offsetof(MomentFrame, header), 0u);
  EXPECT_FALSE(find_message_type("QuadSettings")->has_header);
}

TEST(Msgs, PayloadsHoldVgaAtOrderEight) {
  constexpr std::size_t kVga = 640 * 480;
  static_assert(Limits::MAX_PIXELS == kVga);
  static_assert(Limits::MAX_ORDER == 8);
  // MomentFrame: planar re/im, (m + 1) planes of VGA each
  EXPECT_EQ(std::tuple_size_v<decltype(MomentFrame::moments_re)>, 9 * kVga);
  EXPECT_EQ(std::tuple_size_v<decltype(MomentFrame::moments_im)>, 9 * kVga);
  // RawFrame: (m + 1) frequencies x 4 buckets of uint16 VGA images (~22 MB)
  EXPECT_EQ(std::tuple_size_v<decltype(RawFrame::quad_images)>, 36 * kVga);
  EXPECT_GT(sizeof(RawFrame), 36 * kVga * sizeof(std::uint16_t));
  EXPECT_LT(sizeof(RawFrame), 23'000'000u);
  EXPECT_EQ(std::tuple_size_v<decltype(RangeFrame::returns_range_m)>, Limits::MAX_RETURNS * kVga);
}

TEST(Msgs, FixedStringsTruncateAndTerminate) {
  Header header{};
  EXPECT_TRUE(set_string(header.frame_id, "camera0_optical"));
  EXPECT_EQ(get_string(header.frame_id), "camera0_optical");
  const std::string long_name(100, 'x');
  EXPECT_FALSE(set_string(header.frame_id, long_name));
  EXPECT_EQ(get_string(header.frame_id).size(), header.frame_id.size() - 1);
  EXPECT_EQ(header.frame_id.back(), '\0');
}

}  // namespace
}  // namespace tofpipe::msgs
