// `tofpipe topic list|hz|echo`: which topics exist, how fast they flow, and what their samples
// carry (type, sequence, stamps, header, a type's summary fields; never the pixel arrays).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli_common.hpp"
#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/msgs/moment_frame.hpp"
#include "tofpipe/msgs/node_status.hpp"
#include "tofpipe/runtime/shutdown.hpp"
#include "tofpipe/runtime/topic_statistics.hpp"
#include "tofpipe/transport/discovery.hpp"
#include "tofpipe/transport/runtime.hpp"
#include "tofpipe/transport/topic.hpp"
#include "tofpipe/transport/untyped_subscriber.hpp"

namespace tofpipe::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct TopicOptions {
  std::string topic;
  double window_s = 1.0;
  double duration_s = 0.0;  // 0: until Ctrl-C
  int count = 0;            // 0: until Ctrl-C
  bool types = false;
};

void check_topic_name(const std::string& command, const std::string& topic) {
  const transport::Status valid = transport::validate_topic_name(topic);
  if (!valid.ok()) fail(command, valid.message(), runtime::kExitUsageError);
}

transport::UntypedSubscriber subscribe_untyped(const std::string& command, const std::string& topic,
                                               std::uint64_t history) {
  transport::SubscriberOptions options;
  options.queue_capacity = 16;
  options.history_request = history;
  auto subscriber = transport::UntypedSubscriber::create(topic, options);
  if (!subscriber) fail(command, subscriber.error().message(), runtime::kExitRuntimeFailure);
  return std::move(subscriber).value();
}

void run_list(const TopicOptions& options) {
  connect_to_roudi("topic list");
  auto topics = transport::list_topics();
  if (!topics) fail("topic list", topics.error().message(), runtime::kExitRuntimeFailure);
  for (const auto& info : topics.value()) {
    if (!options.types) {
      fmt::print("{}\n", info.topic);
      continue;
    }
    const auto chunk = transport::peek_topic(info.topic, std::chrono::milliseconds(300));
    if (chunk) {
      fmt::print("{:<48} {} v{} ({})\n", info.topic, chunk->name(), chunk->type_version,
                 format_bytes(chunk->payload_size));
    } else {
      fmt::print("{:<48} (no sample yet)\n", info.topic);
    }
  }
  exit_with(runtime::kExitOk);
}

void run_hz(const TopicOptions& options) {
  check_topic_name("topic hz", options.topic);
  runtime::install_shutdown_handlers();
  connect_to_roudi("topic hz");
  auto subscriber = subscribe_untyped("topic hz", options.topic, 0);
  // Drops from the publisher's per-topic sequence, latency from the frame header when the type
  // has one (same statistics as the nodes report).
  runtime::TopicStatistics statistics(static_cast<std::int64_t>(transport::monotonic_now_ns()));
  std::uint64_t total = 0;
  const auto start = Clock::now();
  auto next_report = start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(options.window_s));
  bool waiting_reported = false;
  while (!runtime::shutdown_requested()) {
    if (options.duration_s > 0 &&
        Clock::now() - start >= std::chrono::duration<double>(options.duration_s)) {
      break;
    }
    if (subscriber.wait_for_data(std::chrono::milliseconds(20))) {
      while (auto sample = subscriber.take()) {
        const auto now = static_cast<std::int64_t>(transport::monotonic_now_ns());
        const msgs::Header* header = sample->header();
        statistics.on_receive(
            sample->info().publish_sequence,
            header != nullptr ? static_cast<std::int64_t>(header->stamp_capture_ns) : 0, now);
        ++total;
      }
    }
    if (Clock::now() >= next_report) {
      next_report += std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(options.window_s));
      const auto s = statistics.snapshot(static_cast<std::int64_t>(transport::monotonic_now_ns()));
      if (s.received_window == 0) {
        if (!waiting_reported || total > 0) {
          fmt::print("{}: no messages{}\n", options.topic,
                     subscriber.connected() ? "" : " (no publisher)");
        }
        waiting_reported = true;
        continue;
      }
      if (s.latency_samples > 0) {
        fmt::print(
            "{}: {:.2f} Hz  ({} msgs, drops {} total)  latency p50 {:.3f} ms p99 {:.3f} ms\n",
            options.topic, s.rate_hz, s.received_total, s.dropped_total, s.latency_p50_us * 1e-3,
            s.latency_p99_us * 1e-3);
      } else {
        fmt::print("{}: {:.2f} Hz  ({} msgs, drops {} total)\n", options.topic, s.rate_hz,
                   s.received_total, s.dropped_total);
      }
      std::fflush(stdout);
    }
  }
  exit_with(total > 0 ? runtime::kExitOk : runtime::kExitRuntimeFailure);
}

void print_sample(const transport::UntypedSample& sample) {
  const auto& info = sample.info();
  const double now_ms = static_cast<double>(transport::monotonic_now_ns()) * 1e-6;
  fmt::print("---\ntype: {} v{}  layout 0x{:016x}  size {}{}\n", info.name(), info.type_version,
             info.layout_hash, format_bytes(info.payload_size),
             sample.type() == nullptr ? "  (not in this build's registry: raw header only)" : "");
  fmt::print("publish_sequence: {}  published {:.3f} ms ago\n", info.publish_sequence,
             now_ms - static_cast<double>(info.stamp_publish_ns) * 1e-6);
  if (const msgs::Header* h = sample.header(); h != nullptr) {
    fmt::print(
        "header: sequence {}  sensor_id {}  capture_plan_id {}  frame_id '{}'\n"
        "        stamp_capture_ns {}  latency (capture -> now) {:.3f} ms\n",
        h->sequence, h->sensor_id, h->capture_plan_id, msgs::get_string(h->frame_id),
        h->stamp_capture_ns, now_ms - static_cast<double>(h->stamp_capture_ns) * 1e-6);
  }
  if (sample.type() == nullptr) return;
  const std::string_view name = sample.type()->name;
  if (name == msgs::MomentFrame::kName) {
    const auto& f = *static_cast<const msgs::MomentFrame*>(sample.data());
    fmt::print("moments: {}x{} m={} base_frequency {:.6g} Hz b0 {}\n", f.width, f.height, f.m,
               f.base_frequency_hz,
               f.b0_source == msgs::MomentFrame::B0_MEASURED ? "measured" : "estimated");
  } else if (name == msgs::NodeStatus::kName) {
    const auto& s = *static_cast<const msgs::NodeStatus*>(sample.data());
    fmt::print("node: {} pid {} state {} message '{}'\n", msgs::get_string(s.node_name), s.pid,
               s.state, msgs::get_string(s.message));
    const std::uint32_t n =
        std::min<std::uint32_t>(s.topic_count, msgs::NodeStatus::MAX_TOPICS_PER_NODE);
    for (std::uint32_t i = 0; i < n; ++i) {
      const auto& t = s.topics[i];
      fmt::print("  {} {}  {:.2f} Hz  p50 {:.3f} ms  p99 {:.3f} ms  msgs {}  drops {}\n",
                 t.direction == msgs::TopicStatistics::DIRECTION_PUBLISH ? "pub" : "sub",
                 msgs::get_string(t.topic), t.rate_hz, t.latency_p50_ms, t.latency_p99_ms,
                 t.messages, t.drops);
    }
  }
}

void run_echo(const TopicOptions& options) {
  check_topic_name("topic echo", options.topic);
  runtime::install_shutdown_handlers();
  connect_to_roudi("topic echo");
  auto subscriber = subscribe_untyped("topic echo", options.topic, 1);
  int printed = 0;
  const auto start = Clock::now();
  while (!runtime::shutdown_requested() && (options.count == 0 || printed < options.count)) {
    if (options.duration_s > 0 &&
        Clock::now() - start >= std::chrono::duration<double>(options.duration_s)) {
      break;
    }
    if (!subscriber.wait_for_data(std::chrono::milliseconds(50))) continue;
    while (options.count == 0 || printed < options.count) {
      auto sample = subscriber.take();
      if (!sample) {
        if (sample.code() == transport::TransportError::layout_mismatch) {
          fmt::print(stderr, "tofpipe topic echo: skipped a sample with a foreign layout\n");
          continue;
        }
        break;
      }
      print_sample(sample.value());
      ++printed;
    }
    std::fflush(stdout);
  }
  if (printed == 0) {
    fail("topic echo", fmt::format("no message received on {}", options.topic),
         runtime::kExitRuntimeFailure);
  }
  exit_with(runtime::kExitOk);
}

}  // namespace

void add_topic_command(CLI::App& root) {
  CLI::App* topic = root.add_subcommand("topic", "Inspect topics (list, hz, echo).");
  topic->require_subcommand(1);

  auto list_options = std::make_shared<TopicOptions>();
  CLI::App* list = topic->add_subcommand(
      "list", "List the topics offered on this host. Exit: 0 ok, 3 RouDi not running.");
  list->add_flag("-t,--types", list_options->types, "also show each topic's message type");
  list->callback([list_options] { run_list(*list_options); });

  auto hz_options = std::make_shared<TopicOptions>();
  CLI::App* hz = topic->add_subcommand(
      "hz",
      "Print a topic's rate, drops (from sequence gaps) and capture latency each window. "
      "Exit: 0 ok, 1 nothing received, 2 bad topic name, 3 RouDi not running.");
  hz->add_option("topic", hz_options->topic, "topic, e.g. /demo/moments")->required();
  hz->add_option("-w,--window", hz_options->window_s, "report window [s]")
      ->check(CLI::Range(0.1, 60.0));
  hz->add_option("-d,--duration", hz_options->duration_s, "stop after this long [s] (0: Ctrl-C)")
      ->check(CLI::Range(0.0, 86400.0));
  hz->callback([hz_options] { run_hz(*hz_options); });

  auto echo_options = std::make_shared<TopicOptions>();
  CLI::App* echo = topic->add_subcommand(
      "echo",
      "Print each sample's type, sequence, stamps and header (not the pixel arrays). "
      "Exit: 0 ok, 1 nothing received, 2 bad topic name, 3 RouDi not running.");
  echo->add_option("topic", echo_options->topic, "topic, e.g. /demo/moments")->required();
  echo->add_option("-n,--count", echo_options->count, "stop after N samples (0: Ctrl-C)")
      ->check(CLI::Range(0, 1'000'000));
  echo->add_option("-d,--duration", echo_options->duration_s, "stop after this long [s]")
      ->check(CLI::Range(0.0, 86400.0));
  echo->callback([echo_options] { run_echo(*echo_options); });
}

}  // namespace tofpipe::cli
