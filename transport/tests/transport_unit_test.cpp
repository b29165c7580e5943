// Transport pieces that need no RouDi: topic names, the RouDi toml reader and the loan-size
// check, errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "child_process.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/raw_frame.hpp"
#include "tofpipe/transport/transport.hpp"

namespace tofpipe::transport {
namespace {

TEST(TransportTopic, ValidNamesMapToAServiceDescription) {
  auto service = topic_to_service("/camera0/moments");
  ASSERT_TRUE(service);
  EXPECT_EQ(service->service, "/camera0/moments");
  EXPECT_EQ(service->instance, "tofpipe");
  EXPECT_EQ(service->event, "v1");
  EXPECT_TRUE(validate_topic_name("/a"));
  EXPECT_TRUE(validate_topic_name("/" + std::string(99, 'x')));
}

TEST(TransportTopic, InvalidNamesSayWhy) {
  struct Case {
    std::string topic;
    std::string why;
  };
  for (const Case& c :
       {Case{"", "too short"}, Case{"camera0", "start with '/'"}, Case{"/camera0/", "end with '/'"},
        Case{"/a//b", "empty segment"}, Case{"/a b", "contains ' '"},
        Case{"/" + std::string(100, 'x'), "limit is 100"}}) {
    Status status = validate_topic_name(c.topic);
    EXPECT_EQ(status.code(), TransportError::invalid_topic_name) << c.topic;
    EXPECT_NE(status.message().find(c.why), std::string::npos) << status.message();
  }
}

TEST(TransportRoudiConfig, TheCheckedInConfigHoldsTheLargestMessages) {
  auto config = load_roudi_config(TOFPIPE_SOURCE_DIR "/config/roudi.toml");
  ASSERT_TRUE(config) << config.error().message();
  EXPECT_EQ(config->largest_chunk_size(), 26'214'400u);
  EXPECT_TRUE(config->payload_fits(sizeof(msgs::MomentFrame), alignof(msgs::MomentFrame)));
  EXPECT_TRUE(config->payload_fits(sizeof(msgs::RawFrame), alignof(msgs::RawFrame)));
  EXPECT_TRUE(config->payload_fits(25'000'000, 8));   // the benchmark's 25 MB frames
  EXPECT_FALSE(config->payload_fits(26'214'400, 8));  // no room left for the headers
  EXPECT_FALSE(config->payload_fits(30'000'000, 8));
  EXPECT_LT(config->total_bytes(), 2'000'000'000u);  // reasonable for a 24 GB /dev/shm
}

std::string write_temp(const std::string& text) {
  const std::string path = testing::scratch_dir("toml") + "/roudi.toml";
  std::ofstream(path) << text;
  return path;
}

TEST(TransportRoudiConfig, MalformedConfigsNameFileAndLine) {
  struct Case {
    std::string text;
    std::string needle;
  };
  for (const Case& c : {
           Case{"[general]\nversion = 1\n[[segment]]\n[[segment.mempool]]\nsize = abc\ncount = 1\n",
                ":5: mempool size must be a positive integer"},
           Case{"[general]\nversion = 2\n", ":2: general.version must be 1"},
           Case{"[[segment.mempool]]\nsize = 128\n",
                ":1: [[segment.mempool]] before any [[segment]]"},
           Case{"[[segment]]\n[[segment.mempool]]\nsize = 100\ncount = 1\n",
                ":3: mempool size must be a multiple of 8"},
           Case{"[[segment]]\n[[segment.mempool]]\nsize = 128\n",
                "mempool 1 needs both size and count"},
           Case{"[general]\nversion = 1\n", "no [[segment.mempool]]"},
           Case{"[whatever]\n", ":1: unknown table"},
       }) {
    const std::string path = write_temp(c.text);
    auto config = load_roudi_config(path);
    ASSERT_FALSE(config) << c.text;
    EXPECT_EQ(config.code(), TransportError::config_error);
    EXPECT_NE(config.error().detail.find(path), std::string::npos) << config.error().detail;
    EXPECT_NE(config.error().detail.find(c.needle), std::string::npos) << config.error().detail;
  }
  auto missing = load_roudi_config("/nonexistent/roudi.toml");
  EXPECT_EQ(missing.code(), TransportError::config_error);
}

TEST(TransportRoudiConfig, UnderscoresAndCommentsAreTomlLike) {
  auto config = load_roudi_config(write_temp(
      "# c\n[general]\nversion = 1 # trailing\n[[segment]]\n[[segment.mempool]]\nsize = 1_048_576\n"
      "count = 4\n[[segment.mempool]]\nsize = 128\ncount = 10\n"));
  ASSERT_TRUE(config) << config.error().message();
  ASSERT_EQ(config->mempools.size(), 2u);
  EXPECT_EQ(config->mempools[0].size, 1'048'576u);
  EXPECT_EQ(config->total_bytes(), 4u * 1'048'576u + 1280u);
}

TEST(TransportRuntime, CreatingBeforeInitIsAnError) {
  auto publisher = Publisher<msgs::MomentFrame>::create("/camera0/moments");
  ASSERT_FALSE(publisher);
  EXPECT_EQ(publisher.code(), TransportError::runtime_not_initialized);
  EXPECT_NE(publisher.error().detail.find("transport::init()"), std::string::npos);
  auto subscriber = Subscriber<msgs::MomentFrame>::create("/camera0/moments");
  EXPECT_EQ(subscriber.code(), TransportError::runtime_not_initialized);
}

TEST(TransportRuntime, MonotonicClockAdvances) {
  const auto a = monotonic_now_ns();
  const auto b = monotonic_now_ns();
  EXPECT_GT(a, 0u);
  EXPECT_GE(b, a);
}

TEST(TransportSharedMemory, HeapAddressesAreNotInSharedMemory) {
  int on_stack = 0;
  EXPECT_FALSE(locate_in_shared_memory(&on_stack).has_value());
}

}  // namespace
}  // namespace tofpipe::transport
