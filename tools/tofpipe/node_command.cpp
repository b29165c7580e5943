// `tofpipe node list`: every node that publishes NodeStatus on /tofpipe/status/<name>, with its
// state and per-topic statistics (rate, latency p50/p99, messages, drops).
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli_common.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/node_status.hpp"
#include "tofpipe/runtime/node.hpp"
#include "tofpipe/transport/discovery.hpp"
#include "tofpipe/transport/runtime.hpp"
#include "tofpipe/transport/subscriber.hpp"

namespace tofpipe::cli {
namespace {

struct NodeListOptions {
  double timeout_s = 1.5;
  bool all = false;
};

std::string_view state_name(std::uint8_t state) {
  switch (state) {
    case msgs::NodeStatus::STATE_STARTING:
      return "starting";
    case msgs::NodeStatus::STATE_RUNNING:
      return "running";
    case msgs::NodeStatus::STATE_STOPPING:
      return "stopped";
    case msgs::NodeStatus::STATE_ERROR:
      return "error";
  }
  return "unknown";
}

void run_node_list(const NodeListOptions& options) {
  connect_to_roudi("node list");
  auto topics = transport::list_topics();
  if (!topics) fail("node list", topics.error().message(), runtime::kExitRuntimeFailure);
  // Subscribe to every status topic at once (history 1: the newest status arrives on connect),
  // then collect for up to the timeout.
  std::vector<transport::Subscriber<msgs::NodeStatus>> subscribers;
  for (const auto& info : topics.value()) {
    if (info.topic.rfind(runtime::kNodeStatusTopicPrefix, 0) != 0) continue;
    auto subscriber = transport::Subscriber<msgs::NodeStatus>::create(
        info.topic, transport::SubscriberOptions{.queue_capacity = 2, .history_request = 1});
    if (subscriber) subscribers.push_back(std::move(subscriber).value());
  }
  std::vector<msgs::NodeStatus> statuses(subscribers.size());
  std::vector<bool> have(subscribers.size(), false);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(options.timeout_s));
  while (std::chrono::steady_clock::now() < deadline &&
         std::count(have.begin(), have.end(), true) < static_cast<long>(have.size())) {
    for (std::size_t i = 0; i < subscribers.size(); ++i) {
      while (auto sample = subscribers[i].take()) {
        statuses[i] = sample.value().get();
        have[i] = true;
      }
    }
    if (!subscribers.empty()) subscribers.front().wait_for_data(std::chrono::milliseconds(20));
  }
  const double now_s = static_cast<double>(transport::monotonic_now_ns()) * 1e-9;
  int shown = 0;
  fmt::print("{:<24} {:>8} {:<9} {:>8}  {}\n", "NODE", "PID", "STATE", "AGE", "MESSAGE");
  for (std::size_t i = 0; i < statuses.size(); ++i) {
    if (!have[i]) continue;
    const msgs::NodeStatus& s = statuses[i];
    const bool alive = ::kill(s.pid, 0) == 0 || errno == EPERM;
    std::string_view state = alive ? state_name(s.state) : "dead";
    if (!alive && !options.all) continue;
    if (s.state == msgs::NodeStatus::STATE_STOPPING && !options.all) continue;
    const double age_s = now_s - static_cast<double>(s.header.stamp_capture_ns) * 1e-9;
    fmt::print("{:<24} {:>8} {:<9} {:>7.1f}s  {}\n", msgs::get_string(s.node_name), s.pid, state,
               age_s, msgs::get_string(s.message));
    const std::uint32_t n =
        std::min<std::uint32_t>(s.topic_count, msgs::NodeStatus::MAX_TOPICS_PER_NODE);
    for (std::uint32_t k = 0; k < n; ++k) {
      const auto& t = s.topics[k];
      if (t.direction == msgs::TopicStatistics::DIRECTION_PUBLISH) {
        fmt::print("    pub {:<40} {:>8.2f} Hz  msgs {}  loan failures {}\n",
                   msgs::get_string(t.topic), t.rate_hz, t.messages, t.drops);
      } else {
        fmt::print("    sub {:<40} {:>8.2f} Hz  p50 {:.3f} ms  p99 {:.3f} ms  msgs {}  drops {}\n",
                   msgs::get_string(t.topic), t.rate_hz, t.latency_p50_ms, t.latency_p99_ms,
                   t.messages, t.drops);
      }
    }
    ++shown;
  }
  if (shown == 0) fmt::print("(no nodes running)\n");
  exit_with(runtime::kExitOk);
}

}  // namespace

void add_node_command(CLI::App& root) {
  CLI::App* node = root.add_subcommand("node", "Inspect running nodes.");
  node->require_subcommand(1);
  auto options = std::make_shared<NodeListOptions>();
  CLI::App* list = node->add_subcommand(
      "list",
      "List the nodes publishing NodeStatus, with per-topic rate, latency and drops. "
      "Exit: 0 ok, 3 RouDi not running.");
  list->add_option("-t,--timeout", options->timeout_s, "how long to collect statuses [s]")
      ->check(CLI::Range(0.1, 60.0));
  list->add_flag("-a,--all", options->all, "also show stopped and dead nodes");
  list->callback([options] { run_node_list(*options); });
}

}  // namespace tofpipe::cli
