// `tofpipe node list`: every node that publishes NodeStatus on /tofpipe/status/<name>, with its
// state and per-topic statistics (rate, latency p50/p99, messages, drops).
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "cli_common.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/node_status.hpp"
#include "tofpipe/runtime/node.hpp"
#include "tofpipe/runtime/shutdown.hpp"
#include "tofpipe/transport/discovery.hpp"
#include "tofpipe/transport/runtime.hpp"
#include "tofpipe/transport/subscriber.hpp"

namespace tofpipe::cli {
namespace {

struct NodeListOptions {
  double timeout_s = 1.5;
  bool all = false;
  double watch_s = -1;      ///< < 0: print once; 0: refresh until Ctrl-C; > 0: for this long [s]
  double interval_s = 1.0;  ///< refresh period with --watch [s]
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

// Status subscriptions by topic, kept across rounds of --watch (history 1: the newest status
// arrives on connect).
struct StatusSubscriptions {
  std::vector<std::string> topics;
  std::vector<transport::Subscriber<msgs::NodeStatus>> subscribers;
  std::vector<msgs::NodeStatus> statuses;
  std::vector<bool> have;

  void discover() {
    auto found = transport::list_topics();
    if (!found) fail("node list", found.error().message(), runtime::kExitRuntimeFailure);
    for (const auto& info : found.value()) {
      if (info.topic.rfind(runtime::kNodeStatusTopicPrefix, 0) != 0) continue;
      if (std::find(topics.begin(), topics.end(), info.topic) != topics.end()) continue;
      auto subscriber = transport::Subscriber<msgs::NodeStatus>::create(
          info.topic, transport::SubscriberOptions{.queue_capacity = 2, .history_request = 1});
      if (!subscriber) continue;
      topics.push_back(info.topic);
      subscribers.push_back(std::move(subscriber).value());
      statuses.emplace_back();
      have.push_back(false);
    }
  }

  // Takes every pending status; returns once each subscription has one or at the deadline.
  void collect(std::chrono::steady_clock::time_point deadline) {
    while (true) {
      for (std::size_t i = 0; i < subscribers.size(); ++i) {
        while (auto sample = subscribers[i].take()) {
          statuses[i] = sample.value().get();
          have[i] = true;
        }
      }
      const bool all = std::count(have.begin(), have.end(), true) == static_cast<long>(have.size());
      if (all || std::chrono::steady_clock::now() >= deadline || runtime::shutdown_requested())
        return;
      if (subscribers.empty()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      } else {
        subscribers.front().wait_for_data(std::chrono::milliseconds(20));
      }
    }
  }
};

void print_statuses(const StatusSubscriptions& subs, const NodeListOptions& options) {
  const double now_s = static_cast<double>(transport::monotonic_now_ns()) * 1e-9;
  int shown = 0;
  fmt::print("{:<24} {:>8} {:<9} {:>8}  {}\n", "NODE", "PID", "STATE", "AGE", "MESSAGE");
  for (std::size_t i = 0; i < subs.statuses.size(); ++i) {
    if (!subs.have[i]) continue;
    const msgs::NodeStatus& s = subs.statuses[i];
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
  std::fflush(stdout);
}

std::chrono::steady_clock::duration seconds(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(s));
}

void run_node_list(const NodeListOptions& options) {
  connect_to_roudi("node list");
  StatusSubscriptions subs;
  subs.discover();
  subs.collect(std::chrono::steady_clock::now() + seconds(options.timeout_s));
  if (options.watch_s < 0) {
    print_statuses(subs, options);
    exit_with(runtime::kExitOk);
  }
  // --watch: a refreshed table every --interval seconds (live statistics), until the duration
  // has passed (0: until Ctrl-C). New nodes are picked up each round.
  runtime::install_shutdown_handlers();
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  while (!runtime::shutdown_requested()) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fmt::print("--- t = {:.1f} s ---\n", elapsed);
    print_statuses(subs, options);
    next += seconds(options.interval_s);
    if (options.watch_s > 0 && next - start > seconds(options.watch_s)) break;
    subs.discover();
    subs.collect(next);
    runtime::sleep_until_or_shutdown(next);
  }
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
  list->add_option("-w,--watch", options->watch_s,
                   "refresh the table every --interval seconds for this long [s] (0: until "
                   "Ctrl-C): live statistics")
      ->check(CLI::Range(0.0, 86400.0));
  list->add_option("-i,--interval", options->interval_s, "refresh period with --watch [s]")
      ->check(CLI::Range(0.2, 60.0));
  list->callback([options] { run_node_list(*options); });
}

}  // namespace tofpipe::cli
