// Multi-process tests of tofpipe::transport against a real RouDi (started here if none runs,
// stopped at teardown if started here). Helper processes: transport_test_node (pub / sub).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <thread>

#include "child_process.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/node_status.hpp"
#include "tofpipe/msgs/velocity_frame.hpp"
#include "tofpipe/transport/transport.hpp"

#ifndef TRANSPORT_TEST_NODE
#error "TRANSPORT_TEST_NODE (path of transport_test_node) must be defined"
#endif

namespace tofpipe::transport {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
using testing::report_lines;
using testing::report_value;

// Starts RouDi for the whole binary (or shares a running one) and stops it at teardown. This
// process itself never registers with RouDi: a stopping RouDi SIGTERMs, then SIGKILLs, every
// registered process. In-process checks therefore run in a forked child (run_registered).
class RoudiEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    const auto started = std::chrono::steady_clock::now();
    auto roudi = RoudiProcess::ensure_running();
    ASSERT_TRUE(roudi) << roudi.error().message();
    roudi_ = std::move(roudi).value();
    std::printf(
        "[roudi] %s in %.0f ms\n",
        roudi_.owns_child() ? "started iox-roudi" : "using the running iox-roudi",
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started)
            .count());
  }
  void TearDown() override {
    auto stopped = roudi_.stop();
    EXPECT_TRUE(stopped) << stopped.message();
  }

 private:
  RoudiProcess roudi_;
};
[[maybe_unused]] auto* const g_roudi = ::testing::AddGlobalTestEnvironment(new RoudiEnvironment);

// Runs `body` in a forked child registered with RouDi; the child's gtest failures are printed
// there and turn into a non-zero exit status, which fails the test here.
template <class Body>
void run_registered(const std::string& name, Body body) {
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    Status status = init({.app_name = name + "_" + std::to_string(::getpid())});
    if (!status) {
      std::fprintf(stderr, "init failed: %s\n", status.message().c_str());
      std::_Exit(3);
    }
    body();
    std::fflush(stdout);
    // exit() (not _exit) so the runtime deregisters from RouDi instead of being reaped as crashed
    std::exit(::testing::Test::HasFailure() ? 1 : 0);
  }
  int wait_status = 0;
  ASSERT_EQ(::waitpid(pid, &wait_status, 0), pid);
  EXPECT_TRUE(WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0)
      << "the registered child failed (its failures are printed above); wait status "
      << wait_status;
}

std::vector<std::string> node(std::initializer_list<std::string> args) {
  std::vector<std::string> argv{TRANSPORT_TEST_NODE};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5);
  return values[std::min(index, values.size() - 1)];
}

// seq -> "segment offset" of the publisher's loaned chunk
std::map<std::string, std::string> publisher_chunks(const std::string& report) {
  std::map<std::string, std::string> chunks;
  for (const auto& row : report_lines(report, "frame")) {
    if (row.size() >= 4) chunks[row[1]] = row[2] + " " + row[3];
  }
  return chunks;
}

TEST(TransportRoudi, VgaMomentFramesFlowAt30FpsBetweenProcessesWithoutCopies) {
  const std::string dir = testing::scratch_dir("flow");
  const std::string pub_report = dir + "/pub.txt", sub_report = dir + "/sub.txt";
  constexpr int kFrames = 90;  // 3 s at 30 fps
  ChildProcess subscriber(
      node({"sub", "topic=/test/flow/moments", "type=moment", "count=" + std::to_string(kFrames),
            "queue=8", "duration_s=30", "report=" + sub_report}),
      dir + "/sub.log");
  ChildProcess publisher(
      node({"pub", "topic=/test/flow/moments", "type=moment", "rate_hz=30",
            "count=" + std::to_string(kFrames), "wait_subscriber_s=10", "report=" + pub_report}),
      dir + "/pub.log");
  ASSERT_TRUE(testing::exited_cleanly(publisher.wait(40s))) << testing::read_file(dir + "/pub.log");
  ASSERT_TRUE(testing::exited_cleanly(subscriber.wait(20s)))
      << testing::read_file(dir + "/sub.log");

  EXPECT_EQ(report_value(pub_report, "published", "published"), kFrames);
  EXPECT_EQ(report_value(pub_report, "published", "loan_failures"), 0);
  EXPECT_EQ(report_value(sub_report, "received", "received"), kFrames);
  EXPECT_EQ(report_value(sub_report, "received", "gaps"), 0);
  EXPECT_EQ(report_value(sub_report, "received", "content_errors"), 0);

  // Zero copy: the subscriber reads each frame at the same offset of the same /dev/shm file the
  // publisher wrote it to, i.e. the same physical chunk.
  const auto chunks = publisher_chunks(pub_report);
  const auto samples = report_lines(sub_report, "sample");
  ASSERT_EQ(samples.size(), static_cast<std::size_t>(kFrames));
  std::vector<double> capture_latency_us, publish_latency_us;
  for (const auto& row : samples) {
    ASSERT_EQ(row.size(), 6u);
    ASSERT_NE(row[2], "none") << "sample " << row[1] << " is not in shared memory";
    ASSERT_TRUE(chunks.count(row[1])) << "sample " << row[1] << " was never published";
    EXPECT_EQ(chunks.at(row[1]), row[2] + " " + row[3]) << "sample " << row[1] << " was copied";
    capture_latency_us.push_back(std::stod(row[4]) / 1e3);
    publish_latency_us.push_back(std::stod(row[5]) / 1e3);
  }
  // Reported, not asserted (speed lives in benchmarks): capture -> receive includes writing the
  // 22 MB frame; publish -> receive is the transport alone.
  std::printf(
      "[latency] VGA m=8 MomentFrame (%zu B), 30 fps: capture->receive p50 %.1f us p99 "
      "%.1f us; publish->receive p50 %.1f us p99 %.1f us\n",
      sizeof(msgs::MomentFrame), percentile(capture_latency_us, 0.5),
      percentile(capture_latency_us, 0.99), percentile(publish_latency_us, 0.5),
      percentile(publish_latency_us, 0.99));
  ::testing::Test::RecordProperty("publish_latency_p50_us",
                                  std::to_string(percentile(publish_latency_us, 0.5)));
  ::testing::Test::RecordProperty("publish_latency_p99_us",
                                  std::to_string(percentile(publish_latency_us, 0.99)));
}

TEST(TransportRoudi, KilledSubscriberLeavesPublisherRunningAndARestartedOneResumes) {
  const std::string dir = testing::scratch_dir("kill");
  const std::string pub_report = dir + "/pub.txt";
  ChildProcess publisher(node({"pub", "topic=/test/kill/moments", "type=moment", "rate_hz=30",
                               "count=0", "report=" + pub_report}),
                         dir + "/pub.log");
  auto frames_published = [&] { return report_lines(pub_report, "frame").size(); };
  auto samples_in = [&](const std::string& report) {
    return report_lines(report, "sample").size();
  };

  // The same runtime name for both runs, as a supervisor restarting a node would use.
  const std::string name = "name=transport_test_restarted_sub";
  ChildProcess first(node({"sub", "topic=/test/kill/moments", "type=moment", "queue=8",
                           "duration_s=30", name, "report=" + dir + "/sub1.txt"}),
                     dir + "/sub1.log");
  for (auto deadline = std::chrono::steady_clock::now() + 15s;
       samples_in(dir + "/sub1.txt") < 10 && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_GE(samples_in(dir + "/sub1.txt"), 10u) << testing::read_file(dir + "/sub1.log");
  first.signal(SIGKILL);  // mid-stream, holding queued chunks
  ASSERT_TRUE(first.wait(5s).has_value());
  const auto published_at_kill = frames_published();

  std::this_thread::sleep_for(1s);
  EXPECT_TRUE(publisher.running()) << testing::read_file(dir + "/pub.log");
  EXPECT_GE(frames_published(), published_at_kill + 20) << "the publisher stalled after the kill";

  const auto restart = std::chrono::steady_clock::now();
  ChildProcess second(node({"sub", "topic=/test/kill/moments", "type=moment", "queue=8", "count=30",
                            "duration_s=30", name, "report=" + dir + "/sub2.txt"}),
                      dir + "/sub2.log");
  while (samples_in(dir + "/sub2.txt") == 0 && second.running() &&
         std::chrono::steady_clock::now() - restart < 30s) {
    std::this_thread::sleep_for(10ms);
  }
  const double resume_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - restart).count();
  ASSERT_TRUE(testing::exited_cleanly(second.wait(30s))) << testing::read_file(dir + "/sub2.log");
  EXPECT_EQ(report_value(dir + "/sub2.txt", "received", "received"), 30);
  EXPECT_EQ(report_value(dir + "/sub2.txt", "received", "content_errors"), 0);
  std::printf("[restart] restarted subscriber got its first frame %.0f ms after its start\n",
              resume_ms);

  publisher.signal(SIGTERM);
  ASSERT_TRUE(testing::exited_cleanly(publisher.wait(5s))) << testing::read_file(dir + "/pub.log");
  EXPECT_EQ(report_value(pub_report, "published", "loan_failures"), 0)
      << "the dead subscriber's chunks starved the publisher";
}

TEST(TransportRoudi, SlowSubscriberDropsOldestCountedExactlyAndNeverSlowsThePublisher) {
  const std::string dir = testing::scratch_dir("slow");
  const std::string pub_report = dir + "/pub.txt", sub_report = dir + "/sub.txt";
  constexpr int kFrames = 300;
  constexpr double kRateHz = 100;
  ChildProcess subscriber(
      node({"sub", "topic=/test/slow/velocity", "type=velocity", "queue=2", "delay_ms=40",
            "idle_exit_ms=1500", "duration_s=60", "report=" + sub_report}),
      dir + "/sub.log");
  ChildProcess publisher(
      node({"pub", "topic=/test/slow/velocity", "type=velocity", "rate_hz=100",
            "count=" + std::to_string(kFrames), "wait_subscriber_s=10", "report=" + pub_report}),
      dir + "/pub.log");
  ASSERT_TRUE(testing::exited_cleanly(publisher.wait(30s))) << testing::read_file(dir + "/pub.log");
  ASSERT_TRUE(testing::exited_cleanly(subscriber.wait(30s)))
      << testing::read_file(dir + "/sub.log");

  const double elapsed_s = *report_value(pub_report, "published", "elapsed_s");
  const double achieved_hz = kFrames / elapsed_s;
  std::printf("[slow] publisher %.1f Hz (target %.0f) with a 25 Hz subscriber\n", achieved_hz,
              kRateHz);
  // Required property: the slow reader does not pace the publisher (a blocking transport would
  // drop it to ~25 Hz). 10 % slack for scheduling noise on a 2-core machine.
  EXPECT_GT(achieved_hz, 0.9 * kRateHz);
  EXPECT_EQ(report_value(pub_report, "published", "published"), kFrames);
  EXPECT_EQ(report_value(pub_report, "published", "loan_failures"), 0);

  const auto received = *report_value(sub_report, "received", "received");
  const auto gaps = *report_value(sub_report, "received", "gaps");
  const auto header_gaps = *report_value(sub_report, "received", "header_gaps");
  const auto first = *report_value(sub_report, "received", "first");
  const auto last = *report_value(sub_report, "received", "last");
  EXPECT_GT(gaps, 0) << "the subscriber was not slow enough to drop anything";
  // Frames dropped before the first one it took (the publisher waited for the subscription, but a
  // loaded machine can delay the first take past 2 queued frames) are the frames before `first`.
  EXPECT_LT(first, 10);
  EXPECT_EQ(last, kFrames - 1);                 // DISCARD_OLDEST_DATA keeps the newest
  EXPECT_EQ(first + received + gaps, kFrames);  // every frame arrived or was counted as dropped
  EXPECT_EQ(gaps, header_gaps);                 // transport counter == header.sequence gaps
  EXPECT_EQ(report_value(sub_report, "received", "content_errors"), 0);
}

// A 30 MB message: larger than the largest mempool (25 MiB) of config/roudi.toml.
struct HugeMessage {
  static constexpr std::string_view kName = "HugeMessage";
  static constexpr std::uint32_t kVersion = 1;
  static constexpr std::uint64_t kLayoutHash = 0x1234;
  std::array<std::uint8_t, 30'000'000> bytes;
};

TEST(TransportRoudi, MessageLargerThanTheLargestMempoolIsAnErrorNotAnAbort) {
  run_registered("MessageLargerThanTheLargestMempoolIsAnEr", [] {
    auto huge = Publisher<HugeMessage>::create("/test/huge");
    ASSERT_FALSE(huge);
    EXPECT_EQ(huge.code(), TransportError::payload_too_large);
    EXPECT_NE(huge.error().detail.find("largest mempool"), std::string::npos)
        << huge.error().detail;
    EXPECT_NE(huge.error().detail.find("roudi.toml"), std::string::npos) << huge.error().detail;

    // The process lives on and the transport still works.
    auto publisher = Publisher<msgs::VelocityFrame>::create("/test/huge/after");
    ASSERT_TRUE(publisher) << publisher.error().message();
    auto loan = publisher->loan();
    ASSERT_TRUE(loan);
    publisher->publish(std::move(loan.value()));
    EXPECT_EQ(publisher->stats().published, 1u);
  });
}

TEST(TransportRoudi, RoudisLiveMempoolsWinOverATomlThatPromisesMore) {
  // The transport is pointed at a toml claiming a 64 MiB pool, but RouDi runs with
  // config/roudi.toml (25 MiB): the check must follow RouDi (its MemPool introspection), or the
  // 30 MB loan would abort the process.
  const std::string toml = testing::scratch_dir("lying_toml") + "/roudi.toml";
  std::FILE* file = std::fopen(toml.c_str(), "w");
  ASSERT_NE(file, nullptr);
  std::fputs(
      "[general]\nversion = 1\n[[segment]]\n[[segment.mempool]]\nsize = 67108864\ncount = 4\n",
      file);
  std::fclose(file);
  std::fflush(stdout);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    Status status = init({.app_name = "transport_lying_toml_" + std::to_string(::getpid()),
                          .roudi_config_path = toml});
    if (!status) std::_Exit(3);
    auto huge = Publisher<HugeMessage>::create("/test/huge/lying");
    EXPECT_EQ(huge.code(), TransportError::payload_too_large);
    if (!huge) {
      EXPECT_NE(huge.error().detail.find("introspection"), std::string::npos)
          << huge.error().detail;
      EXPECT_NE(huge.error().detail.find("another config"), std::string::npos)
          << huge.error().detail;
    }
    auto fits = Publisher<msgs::MomentFrame>::create("/test/huge/lying_ok");
    EXPECT_TRUE(fits) << fits.error().message();
    std::fflush(stdout);
    std::exit(::testing::Test::HasFailure() ? 1 : 0);
  }
  int wait_status = 0;
  ASSERT_EQ(::waitpid(pid, &wait_status, 0), pid);
  EXPECT_TRUE(WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0) << wait_status;
}

TEST(TransportRoudi, TooManyOpenLoansFailWithoutAbort) {
  run_registered("TooManyOpenLoansFailWithoutAbort", [] {
    auto publisher = Publisher<msgs::NodeStatus>::create("/test/loans");
    ASSERT_TRUE(publisher) << publisher.error().message();
    std::vector<Loan<msgs::NodeStatus>> held;
    TransportError last = TransportError::ok;
    for (int i = 0; i < 12; ++i) {
      auto loan = publisher->loan();
      if (!loan) {
        last = loan.code();
        break;
      }
      held.push_back(std::move(loan.value()));
    }
    EXPECT_EQ(held.size(), 8u);  // iceoryx 2.0: MAX_CHUNKS_ALLOCATED_PER_PUBLISHER_SIMULTANEOUSLY
    EXPECT_EQ(last, TransportError::loan_failed);
    held.clear();  // returns the chunks
    EXPECT_TRUE(publisher->loan());
  });
}

// What a reader built from an older msgs/MomentFrame.msg would look like: same name, different
// layout.
struct StaleMomentFrame {
  static constexpr std::string_view kName = "MomentFrame";
  static constexpr std::uint32_t kVersion = msgs::MomentFrame::kVersion;
  static constexpr std::uint64_t kLayoutHash = msgs::MomentFrame::kLayoutHash ^ 0xFF;
  std::array<float, 256> moments;
};

TEST(TransportRoudi, LayoutHashMismatchIsAClearError) {
  run_registered("LayoutHashMismatchIsAClearError", [] {
    auto subscriber = Subscriber<msgs::MomentFrame>::create(
        "/test/mismatch", {.queue_capacity = 2, .history_request = 1});
    ASSERT_TRUE(subscriber) << subscriber.error().message();
    // An untyped reader (tofpipe topic echo) takes any chunk but does not vouch for its layout.
    auto untyped =
        UntypedSubscriber::create("/test/mismatch", {.queue_capacity = 2, .history_request = 1});
    ASSERT_TRUE(untyped) << untyped.error().message();
    auto publisher = Publisher<StaleMomentFrame>::create("/test/mismatch", {.history_capacity = 1});
    ASSERT_TRUE(publisher) << publisher.error().message();
    for (auto deadline = std::chrono::steady_clock::now() + 5s;
         !publisher->has_subscribers() && std::chrono::steady_clock::now() < deadline;) {
      std::this_thread::sleep_for(5ms);
    }
    auto loan = publisher->loan();
    ASSERT_TRUE(loan);
    loan.value()->moments.fill(1.0f);
    publisher->publish(std::move(loan.value()));

    ASSERT_TRUE(subscriber->wait_for_data(5s));
    auto sample = subscriber->take();
    ASSERT_FALSE(sample);
    EXPECT_EQ(sample.code(), TransportError::layout_mismatch);
    EXPECT_EQ(subscriber->stats().layout_mismatches, 1u);
    EXPECT_EQ(subscriber->stats().received, 0u);
    const std::string why = subscriber->mismatch_description();
    char expected_hash[32], got_hash[32];
    std::snprintf(expected_hash, sizeof expected_hash, "0x%016llx",
                  static_cast<unsigned long long>(msgs::MomentFrame::kLayoutHash));
    std::snprintf(got_hash, sizeof got_hash, "0x%016llx",
                  static_cast<unsigned long long>(StaleMomentFrame::kLayoutHash));
    EXPECT_NE(why.find("/test/mismatch"), std::string::npos) << why;
    EXPECT_NE(why.find(expected_hash), std::string::npos) << why;
    EXPECT_NE(why.find(got_hash), std::string::npos) << why;
    EXPECT_NE(why.find("rebuild"), std::string::npos) << why;
    EXPECT_FALSE(subscriber->has_data());  // the refused chunk went back to its pool

    ASSERT_TRUE(untyped->wait_for_data(5s));
    auto raw = untyped->take();
    ASSERT_TRUE(raw) << to_string(raw.code());
    EXPECT_EQ(raw->info().name(), "MomentFrame");
    EXPECT_EQ(raw->size(), sizeof(StaleMomentFrame));
    EXPECT_EQ(raw->type(), nullptr);    // the registry's MomentFrame has another hash
    EXPECT_EQ(raw->header(), nullptr);  // so its bytes are not read as a header
  });
}

TEST(TransportRoudi, DiscoveryListsTopicsAndTheUntypedReaderReadsHeaders) {
  run_registered("DiscoveryListsTopicsAndTheUntypedReaderR", [] {
    // history 1: a latched status topic, so a late reader (peek_topic) still gets the last one
    auto publisher =
        Publisher<msgs::NodeStatus>::create("/test/discovery/status", {.history_capacity = 1});
    ASSERT_TRUE(publisher) << publisher.error().message();
    auto reader = UntypedSubscriber::create("/test/discovery/status", {.queue_capacity = 4});
    ASSERT_TRUE(reader) << reader.error().message();
    for (auto deadline = std::chrono::steady_clock::now() + 5s;
         !publisher->has_subscribers() && std::chrono::steady_clock::now() < deadline;) {
      std::this_thread::sleep_for(5ms);
    }
    auto loan = publisher->loan();
    ASSERT_TRUE(loan);
    msgs::NodeStatus& status = loan.value().get();
    status = msgs::NodeStatus{};
    status.header.sequence = 41;
    status.header.stamp_capture_ns = monotonic_now_ns();
    msgs::set_string(status.node_name, "discovery_test");
    publisher->publish(std::move(loan.value()));

    ASSERT_TRUE(reader->wait_for_data(5s));
    auto sample = reader->take();
    ASSERT_TRUE(sample) << to_string(sample.code());
    EXPECT_EQ(sample->info().name(), "NodeStatus");
    EXPECT_EQ(sample->size(), sizeof(msgs::NodeStatus));
    ASSERT_NE(sample->type(), nullptr);
    EXPECT_EQ(sample->type()->layout_hash, msgs::NodeStatus::kLayoutHash);
    ASSERT_NE(sample->header(), nullptr);
    EXPECT_EQ(sample->header()->sequence, 41u);
    EXPECT_GE(sample->header()->stamp_publish_ns, sample->header()->stamp_capture_ns);
    EXPECT_TRUE(locate_in_shared_memory(sample->data()).has_value());

    auto topics = list_topics();
    ASSERT_TRUE(topics) << topics.error().message();
    const bool listed = std::any_of(topics->begin(), topics->end(), [](const TopicInfo& t) {
      return t.topic == "/test/discovery/status";
    });
    EXPECT_TRUE(listed);

    auto peeked = peek_topic("/test/discovery/status", 2000ms);
    ASSERT_TRUE(peeked) << peeked.error().message();
    EXPECT_EQ(peeked->name(), "NodeStatus");
    EXPECT_EQ(peeked->layout_hash, msgs::NodeStatus::kLayoutHash);
  });
}

}  // namespace
}  // namespace tofpipe::transport
