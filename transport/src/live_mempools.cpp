// RouDi publishes its mempool layout on the introspection service {"Introspection", "RouDi_ID",
// "MemPool"} about once a second (measured 0.2-0.8 s to the first sample). Segment id 0 is the
// management segment (iceoryx's internal chunks); user payloads live in the segments after it.
#include "live_mempools.hpp"

#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <string_view>
#include <thread>

#include "iceoryx_posh/popo/subscriber.hpp"
#include "iceoryx_posh/roudi/introspection_types.hpp"

namespace tofpipe::transport::detail {
namespace {

// Longer than RouDi's introspection send interval (1 s), so one sample always arrives in time.
constexpr std::chrono::milliseconds kProbeTimeout{1500};

struct Probe {
  std::mutex mutex;
  std::condition_variable done_cv;
  bool started = false;
  bool done = false;
  std::uint64_t largest = 0;
  // Heap-held and never destroyed: in a process forked after init() the thread does not exist,
  // and neither joining nor destroying a joinable std::thread is allowed there.
  std::thread* worker = nullptr;
  pid_t owner = -1;
};

Probe& probe() {
  static Probe instance;
  return instance;
}

void join_probe() {
  Probe& p = probe();
  if (p.worker != nullptr && p.owner == ::getpid() && p.worker->joinable()) p.worker->join();
}

void run_probe() {
  std::uint64_t largest = 0;
  {
    iox::popo::SubscriberOptions options;
    options.queueCapacity = 1;
    options.historyRequest = 1;
    constexpr std::string_view kNodeName = "tofpipe_mempool_probe";
    options.nodeName =
        iox::NodeName_t(iox::cxx::TruncateToCapacity, kNodeName.data(), kNodeName.size());
    iox::popo::Subscriber<iox::roudi::MemPoolIntrospectionInfoContainer> subscriber(
        iox::roudi::IntrospectionMempoolService, options);
    const auto deadline = std::chrono::steady_clock::now() + kProbeTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto sample = subscriber.take();
      if (!sample.has_error()) {
        for (const auto& segment : *sample.value()) {
          if (segment.m_id == 0) continue;  // management segment
          for (const auto& pool : segment.m_mempoolInfo) {
            largest = std::max<std::uint64_t>(largest, pool.m_chunkPayloadSize);
          }
        }
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds{5});
    }
  }
  Probe& p = probe();
  std::lock_guard lock(p.mutex);
  p.largest = largest;
  p.done = true;
  p.done_cv.notify_all();
}

}  // namespace

void start_live_mempool_probe() {
  Probe& p = probe();
  std::lock_guard lock(p.mutex);
  if (p.started) return;
  p.started = true;
  p.owner = ::getpid();
  p.worker = new std::thread(run_probe);
  // Registered after initRuntime: runs before the runtime's static destructor, so the probe's
  // subscriber never outlives the runtime.
  ::atexit(join_probe);
}

std::uint64_t live_largest_chunk_size(std::chrono::milliseconds wait) noexcept {
  Probe& p = probe();
  std::unique_lock lock(p.mutex);
  if (!p.started) return 0;
  p.done_cv.wait_for(lock, wait, [&] { return p.done; });
  return p.done ? p.largest : 0;
}

}  // namespace tofpipe::transport::detail
