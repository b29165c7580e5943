// Transport latency and throughput over iceoryx shared memory, between processes:
//   BM_TransportLatency/<bytes>/<subscribers>    paced publisher (1 MB: 200 Hz, 25 MB: 30 Hz),
//       p50/p99 of publish() -> take() in each subscriber [us]
//   BM_TransportThroughput/<bytes>/<subscribers> publisher as fast as it can loan for 2 s,
//       frames/s delivered per subscriber and published, drops (DISCARD_OLDEST_DATA)
// Payloads are not touched (zero copy: cost is independent of size; writing the frame is the
// producer's work, not the transport's). Starts iox-roudi (config/roudi.toml) if none runs.
// This process never registers with RouDi (a stopping RouDi kills registered processes): each
// publisher and subscriber is a forked child; results come back through a shared mapping.
//
// Run: build/bench/transport_bench   (numbers in docs/transport.md)
#include <benchmark/benchmark.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "tofpipe/msgs/header.hpp"
#include "tofpipe/transport/transport.hpp"

namespace {

namespace tp = tofpipe::transport;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

template <std::size_t Bytes>
struct BenchFrame {
  static constexpr std::string_view kName = "BenchFrame";
  static constexpr std::uint32_t kVersion = 1;
  static constexpr std::uint64_t kLayoutHash = 0xbe9c000000000000ull ^ Bytes;
  tofpipe::msgs::Header header;
  std::array<std::uint8_t, Bytes - sizeof(tofpipe::msgs::Header)> payload;
};
static_assert(sizeof(BenchFrame<1'000'000>) == 1'000'000);
static_assert(sizeof(BenchFrame<25'000'000>) == 25'000'000);

constexpr int kMaxSubscribers = 3;
constexpr std::size_t kMaxSamples = 4096;

// Shared between this process and its forked children (MAP_SHARED | MAP_ANONYMOUS).
struct SharedResults {
  std::atomic<int> subscribers_ready;
  std::atomic<int> publisher_done;
  std::atomic<std::uint64_t> published;
  std::atomic<std::uint64_t> loan_failures;
  std::atomic<std::uint64_t> publish_elapsed_ns;
  struct PerSubscriber {
    std::atomic<std::uint64_t> received;
    std::atomic<std::uint64_t> drops;
    std::atomic<std::uint64_t> elapsed_ns;  // first to last sample
    std::atomic<std::uint64_t> latency_count;
    std::array<std::uint32_t, kMaxSamples> latency_ns;
  };
  std::array<PerSubscriber, kMaxSubscribers> subscribers;
};

SharedResults* map_results() {
  void* memory = ::mmap(nullptr, sizeof(SharedResults), PROT_READ | PROT_WRITE,
                        MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (memory == MAP_FAILED) return nullptr;
  return new (memory) SharedResults{};
}

[[noreturn]] void child_exit(int code) {
  std::fflush(stdout);
  std::exit(code);  // deregisters the child's runtime from RouDi
}

bool child_init(const char* role, int index) {
  tp::Status status =
      tp::init({.app_name = std::string{"transport_bench_"} + role + "_" + std::to_string(index) +
                            "_" + std::to_string(::getpid())});
  if (!status) std::fprintf(stderr, "transport_bench: %s\n", status.message().c_str());
  return status.ok();
}

template <class Frame>
void run_subscriber(SharedResults& results, int index, const std::string& topic,
                    std::uint64_t queue) {
  if (!child_init("sub", index)) child_exit(3);
  auto subscriber = tp::Subscriber<Frame>::create(topic, {.queue_capacity = queue});
  if (!subscriber) child_exit(4);
  while (!subscriber->connected()) std::this_thread::sleep_for(1ms);
  ++results.subscribers_ready;
  auto& mine = results.subscribers[static_cast<std::size_t>(index)];
  Clock::time_point first{}, last{};
  while (true) {
    if (!subscriber->wait_for_data(20ms)) {
      if (results.publisher_done.load()) break;
      continue;
    }
    while (auto sample = subscriber->take()) {
      const std::uint64_t now = tp::monotonic_now_ns();
      const std::uint64_t latency = now - sample->info().stamp_publish_ns;
      const std::uint64_t n = mine.latency_count.load(std::memory_order_relaxed);
      if (n < kMaxSamples) {
        mine.latency_ns[n] =
            static_cast<std::uint32_t>(std::min<std::uint64_t>(latency, UINT32_MAX));
        mine.latency_count.store(n + 1, std::memory_order_relaxed);
      }
      last = Clock::now();
      if (mine.received.fetch_add(1) == 0) first = last;
    }
  }
  mine.drops = subscriber->stats().sequence_gaps;
  mine.elapsed_ns = static_cast<std::uint64_t>(std::chrono::nanoseconds(last - first).count());
  child_exit(0);
}

template <class Frame>
void run_publisher(SharedResults& results, const std::string& topic, int subscribers,
                   double rate_hz, std::chrono::milliseconds duration, std::uint64_t max_frames) {
  if (!child_init("pub", 0)) child_exit(3);
  auto publisher = tp::Publisher<Frame>::create(topic);
  if (!publisher) {
    std::fprintf(stderr, "transport_bench: %s\n", publisher.error().message().c_str());
    child_exit(4);
  }
  const auto ready_deadline = Clock::now() + 10s;
  while (results.subscribers_ready.load() < subscribers && Clock::now() < ready_deadline) {
    std::this_thread::sleep_for(1ms);
  }
  std::this_thread::sleep_for(50ms);  // let the subscriptions settle
  const auto start = Clock::now();
  const auto period = rate_hz > 0
                          ? std::chrono::nanoseconds{static_cast<std::int64_t>(1e9 / rate_hz)}
                          : std::chrono::nanoseconds{0};
  auto next = start;
  std::uint64_t sent = 0;
  while (Clock::now() - start < duration && sent < max_frames) {
    auto loan = publisher->loan();
    if (!loan) {
      std::this_thread::yield();
      continue;
    }
    Frame& frame = loan.value().get();
    frame.header.sequence = sent;
    frame.header.stamp_capture_ns = tp::monotonic_now_ns();
    publisher->publish(std::move(loan.value()));
    ++sent;
    if (period.count() > 0) {
      next += period;
      std::this_thread::sleep_until(next);
    }
  }
  results.publish_elapsed_ns =
      static_cast<std::uint64_t>(std::chrono::nanoseconds(Clock::now() - start).count());
  results.published = publisher->stats().published;
  results.loan_failures = publisher->stats().loan_failures;
  std::this_thread::sleep_for(200ms);  // let subscribers drain before they see "done"
  results.publisher_done = 1;
  child_exit(0);
}

struct Scenario {
  int subscribers;
  double rate_hz;  // 0: as fast as possible
  std::chrono::milliseconds duration;
  std::uint64_t max_frames;
  std::uint64_t queue;
};

template <class Frame>
bool run_scenario(benchmark::State& state, const Scenario& scenario, int run_id) {
  SharedResults* results = map_results();
  if (results == nullptr) {
    state.SkipWithError("mmap failed");
    return false;
  }
  const std::string topic = "/bench/transport/" + std::to_string(sizeof(Frame)) + "_" +
                            std::to_string(scenario.subscribers) + "_" + std::to_string(run_id);
  std::fflush(stdout);
  std::vector<pid_t> children;
  for (int i = 0; i < scenario.subscribers; ++i) {
    const pid_t pid = ::fork();
    if (pid == 0) run_subscriber<Frame>(*results, i, topic, scenario.queue);
    children.push_back(pid);
  }
  const pid_t publisher = ::fork();
  if (publisher == 0) {
    run_publisher<Frame>(*results, topic, scenario.subscribers, scenario.rate_hz, scenario.duration,
                         scenario.max_frames);
  }
  children.push_back(publisher);
  bool ok = true;
  for (pid_t pid : children) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    ok = ok && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  }
  if (!ok) {
    state.SkipWithError("a publisher or subscriber process failed (see stderr)");
    ::munmap(results, sizeof(SharedResults));
    return false;
  }
  std::vector<double> latencies_us;
  double delivered_per_s = 0, drops = 0;
  for (int i = 0; i < scenario.subscribers; ++i) {
    const auto& sub = results->subscribers[static_cast<std::size_t>(i)];
    for (std::uint64_t k = 0; k < sub.latency_count.load(); ++k) {
      latencies_us.push_back(sub.latency_ns[k] / 1e3);
    }
    if (sub.elapsed_ns.load() > 0) {
      delivered_per_s +=
          (static_cast<double>(sub.received.load()) - 1) / (sub.elapsed_ns.load() / 1e9);
    }
    drops += static_cast<double>(sub.drops.load());
  }
  std::sort(latencies_us.begin(), latencies_us.end());
  auto pct = [&](double p) {
    if (latencies_us.empty()) return 0.0;
    return latencies_us[static_cast<std::size_t>(p * static_cast<double>(latencies_us.size() - 1))];
  };
  state.counters["p50_us"] = pct(0.50);
  state.counters["p99_us"] = pct(0.99);
  state.counters["max_us"] = latencies_us.empty() ? 0.0 : latencies_us.back();
  state.counters["frames_per_s_per_sub"] = delivered_per_s / scenario.subscribers;
  state.counters["published_per_s"] =
      static_cast<double>(results->published.load()) / (results->publish_elapsed_ns.load() / 1e9);
  state.counters["drops_per_sub"] = drops / scenario.subscribers;
  state.SetIterationTime(results->publish_elapsed_ns.load() / 1e9);
  ::munmap(results, sizeof(SharedResults));
  return true;
}

int g_run_id = 0;

template <std::size_t Bytes>
void BM_TransportLatency(benchmark::State& state) {
  const int subscribers = static_cast<int>(state.range(0));
  const bool big = Bytes > 10'000'000;
  // Paced well below what the subscribers can take, so this is latency, not queueing.
  const Scenario scenario{subscribers, big ? 30.0 : 200.0, big ? 4000ms : 2000ms, 400, 2};
  for (auto _ : state) {
    if (!run_scenario<BenchFrame<Bytes>>(state, scenario, ++g_run_id)) break;
  }
}

template <std::size_t Bytes>
void BM_TransportThroughput(benchmark::State& state) {
  const int subscribers = static_cast<int>(state.range(0));
  // Queue 2 for 25 MB frames: 3 subscribers x (2 queued + 1 held) + 2 loans fit the 16 chunks
  // of the largest mempool.
  const Scenario scenario{subscribers, 0.0, 2000ms, 1'000'000, Bytes > 10'000'000 ? 2u : 4u};
  for (auto _ : state) {
    if (!run_scenario<BenchFrame<Bytes>>(state, scenario, ++g_run_id)) break;
  }
}

BENCHMARK(BM_TransportLatency<1'000'000>)
    ->Arg(1)
    ->Arg(3)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TransportLatency<25'000'000>)
    ->Arg(1)
    ->Arg(3)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TransportThroughput<1'000'000>)
    ->Arg(1)
    ->Arg(3)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TransportThroughput<25'000'000>)
    ->Arg(1)
    ->Arg(3)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  auto roudi = tp::RoudiProcess::ensure_running();
  if (!roudi) {
    std::fprintf(stderr, "transport_bench: %s\n", roudi.error().message().c_str());
    return 1;
  }
  std::printf("iox-roudi: %s\n", roudi->owns_child() ? "started for this run" : "already running");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return roudi->stop() ? 0 : 1;
}
