// Helper process for the multi-process transport tests: a publisher or a subscriber of
// MomentFrame (VGA, m = 8) or VelocityFrame, configured by key=value arguments, writing what it
// did to a report file, one line per frame (flushed, so a test can read it while it runs or after
// a kill -9).
//
//   transport_test_node pub topic=/t type=moment rate_hz=30 count=90 report=/tmp/p.txt
//   transport_test_node sub topic=/t type=moment count=90 queue=8 delay_ms=0 idle_exit_ms=2000
//                           duration_s=10 report=/tmp/s.txt name=sub1
//
// Report lines:
//   pub:  "frame <seq> <segment> <offset>" ... "published <n> elapsed_s <s> loan_failures <n>"
//   sub:  "sample <seq> <segment> <offset> <latency_capture_ns> <latency_publish_ns>" ...
//         "received <n> gaps <n> header_gaps <n> mismatches <n> first <seq> last <seq>
//          content_errors <n>"
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <thread>

#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/velocity_frame.hpp"
#include "tofpipe/transport/transport.hpp"

namespace tp = tofpipe::transport;
namespace msgs = tofpipe::msgs;

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

struct Args {
  std::map<std::string, std::string> values;
  std::string get(const std::string& key, const std::string& fallback = "") const {
    auto it = values.find(key);
    return it == values.end() ? fallback : it->second;
  }
  double number(const std::string& key, double fallback) const {
    auto it = values.find(key);
    return it == values.end() ? fallback : std::atof(it->second.c_str());
  }
};

constexpr std::uint32_t kWidth = 640, kHeight = 480, kOrder = 8;
constexpr std::size_t kPlane = std::size_t{kWidth} * kHeight;

// Known content: every element of plane j of frame `seq` is (seq % 1000) + j (re) and its negative
// (im); the subscriber checks the first, middle and last element of every plane.
float pattern(std::uint64_t seq, std::uint32_t j) {
  return static_cast<float>(seq % 1000 + j);
}

void fill(msgs::MomentFrame& frame, std::uint64_t seq) {
  frame.width = kWidth;
  frame.height = kHeight;
  frame.m = kOrder;
  frame.b0_source = msgs::MomentFrame::B0_MEASURED;
  frame.base_frequency_hz = 20e6;
  for (std::uint32_t j = 0; j <= kOrder; ++j) {
    std::fill_n(frame.moments_re.begin() + j * kPlane, kPlane, pattern(seq, j));
    std::fill_n(frame.moments_im.begin() + j * kPlane, kPlane, -pattern(seq, j));
  }
  std::fill_n(frame.status.begin(), kPlane, std::uint8_t{0});
}

void fill(msgs::VelocityFrame& frame, std::uint64_t seq) {
  frame.width = kWidth;
  frame.height = kHeight;
  frame.max_unambiguous_velocity_mps = 10.0f;
  std::fill_n(frame.velocity_mps.begin(), kPlane, pattern(seq, 0));
}

bool check(const msgs::MomentFrame& frame, std::uint64_t seq) {
  if (frame.width != kWidth || frame.height != kHeight || frame.m != kOrder) return false;
  for (std::uint32_t j = 0; j <= kOrder; ++j) {
    for (std::size_t i : {std::size_t{0}, kPlane / 2, kPlane - 1}) {
      if (frame.moments_re[j * kPlane + i] != pattern(seq, j)) return false;
      if (frame.moments_im[j * kPlane + i] != -pattern(seq, j)) return false;
    }
  }
  return true;
}

bool check(const msgs::VelocityFrame& frame, std::uint64_t seq) {
  return frame.width == kWidth && frame.velocity_mps[0] == pattern(seq, 0) &&
         frame.velocity_mps[kPlane - 1] == pattern(seq, 0);
}

std::string location_text(const void* p) {
  auto location = tp::locate_in_shared_memory(p);
  if (!location) return "none 0";
  return location->segment + " " + std::to_string(location->offset);
}

template <class M>
int run_publisher(const Args& args, std::FILE* report) {
  auto publisher = tp::Publisher<M>::create(args.get("topic"), {.history_capacity = 1});
  if (!publisher) {
    std::fprintf(stderr, "publisher: %s\n", publisher.error().message().c_str());
    return 3;
  }
  const double rate_hz = args.number("rate_hz", 30);
  const auto count = static_cast<std::uint64_t>(args.number("count", 0));
  const auto period = std::chrono::nanoseconds{static_cast<std::int64_t>(1e9 / rate_hz)};
  // Wait for the expected subscribers so a test's frame count is exact.
  const auto wait_subscriber_s = args.number("wait_subscriber_s", 0);
  const auto wait_until = std::chrono::steady_clock::now() +
                          std::chrono::milliseconds{static_cast<int>(wait_subscriber_s * 1000)};
  while (!publisher->has_subscribers() && std::chrono::steady_clock::now() < wait_until &&
         !g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds{5});
  }
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  std::uint64_t seq = 0;
  while (!g_stop && (count == 0 || seq < count)) {
    auto loan = publisher->loan();
    if (loan) {
      M& frame = loan.value().get();
      frame.header.stamp_capture_ns = tp::monotonic_now_ns();
      frame.header.sequence = seq;
      frame.header.sensor_id = 0;
      frame.header.capture_plan_id = 0;
      msgs::set_string(frame.header.frame_id, "camera0_optical");
      fill(frame, seq);
      std::fprintf(report, "frame %llu %s\n", static_cast<unsigned long long>(seq),
                   location_text(&frame).c_str());
      std::fflush(report);
      publisher->publish(std::move(loan.value()));
    }
    ++seq;  // a failed loan is a frame the sensor lost: a gap the subscribers must count
    next += period;
    std::this_thread::sleep_until(next);
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(report, "published %llu elapsed_s %.6f loan_failures %llu\n",
               static_cast<unsigned long long>(publisher->stats().published), elapsed,
               static_cast<unsigned long long>(publisher->stats().loan_failures));
  std::fflush(report);
  return 0;
}

template <class M>
int run_subscriber(const Args& args, std::FILE* report) {
  tp::SubscriberOptions options;
  options.queue_capacity = static_cast<std::uint64_t>(args.number("queue", 4));
  auto subscriber = tp::Subscriber<M>::create(args.get("topic"), options);
  if (!subscriber) {
    std::fprintf(stderr, "subscriber: %s\n", subscriber.error().message().c_str());
    return 3;
  }
  std::printf("ready\n");
  std::fflush(stdout);
  const auto count = static_cast<std::uint64_t>(args.number("count", 0));
  const auto delay = std::chrono::milliseconds{static_cast<int>(args.number("delay_ms", 0))};
  const auto idle_exit =
      std::chrono::milliseconds{static_cast<int>(args.number("idle_exit_ms", 0))};
  const auto deadline =
      std::chrono::steady_clock::now() +
      std::chrono::milliseconds{static_cast<int>(args.number("duration_s", 30) * 1000)};
  std::uint64_t received = 0, header_gaps = 0, content_errors = 0, first = 0, last = 0;
  bool have_last = false;
  auto last_data = std::chrono::steady_clock::now();
  while (!g_stop && std::chrono::steady_clock::now() < deadline &&
         (count == 0 || received < count)) {
    if (!subscriber->wait_for_data(std::chrono::milliseconds{50})) {
      if (have_last && idle_exit.count() > 0 &&
          std::chrono::steady_clock::now() - last_data > idle_exit)
        break;
      continue;
    }
    auto sample = subscriber->take();
    if (!sample) continue;
    const std::uint64_t now = tp::monotonic_now_ns();
    const M& frame = sample.value().get();
    const std::uint64_t seq = frame.header.sequence;
    if (!check(frame, seq)) ++content_errors;
    if (have_last && seq > last + 1) header_gaps += seq - last - 1;
    if (!have_last) first = seq;
    last = seq;
    have_last = true;
    ++received;
    last_data = std::chrono::steady_clock::now();
    std::fprintf(report, "sample %llu %s %llu %llu\n", static_cast<unsigned long long>(seq),
                 location_text(&frame).c_str(),
                 static_cast<unsigned long long>(now - frame.header.stamp_capture_ns),
                 static_cast<unsigned long long>(now - frame.header.stamp_publish_ns));
    std::fflush(report);
    sample.value().release();
    if (delay.count() > 0) std::this_thread::sleep_for(delay);
  }
  const auto stats = subscriber->stats();
  std::fprintf(report,
               "received %llu gaps %llu header_gaps %llu mismatches %llu first %llu last %llu "
               "content_errors %llu\n",
               static_cast<unsigned long long>(received),
               static_cast<unsigned long long>(stats.sequence_gaps),
               static_cast<unsigned long long>(header_gaps),
               static_cast<unsigned long long>(stats.layout_mismatches),
               static_cast<unsigned long long>(first), static_cast<unsigned long long>(last),
               static_cast<unsigned long long>(content_errors));
  std::fflush(report);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s pub|sub key=value...\n", argv[0]);
    return 2;
  }
  Args args;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto equals = arg.find('=');
    if (equals == std::string::npos) {
      std::fprintf(stderr, "argument '%s' is not key=value\n", arg.c_str());
      return 2;
    }
    args.values[arg.substr(0, equals)] = arg.substr(equals + 1);
  }
  ::signal(SIGTERM, on_signal);
  ::signal(SIGINT, on_signal);
  const std::string mode = argv[1];
  const std::string name =
      args.get("name", "transport_test_" + mode + "_" + std::to_string(::getpid()));
  if (auto status = tp::init({.app_name = name}); !status) {
    std::fprintf(stderr, "%s\n", status.message().c_str());
    return 4;
  }
  std::FILE* report = std::fopen(args.get("report", "/dev/null").c_str(), "w");
  if (report == nullptr) return 5;
  const std::string type = args.get("type", "moment");
  int rc = 2;
  if (mode == "pub" && type == "moment") rc = run_publisher<msgs::MomentFrame>(args, report);
  if (mode == "pub" && type == "velocity") rc = run_publisher<msgs::VelocityFrame>(args, report);
  if (mode == "sub" && type == "moment") rc = run_subscriber<msgs::MomentFrame>(args, report);
  if (mode == "sub" && type == "velocity") rc = run_subscriber<msgs::VelocityFrame>(args, report);
  std::fclose(report);
  return rc;
}
