// The node base every tofpipe node uses (a thin shell in the spirit of ROS 2 / PX4 modules):
//
//   int main(int argc, char** argv) {
//     return tofpipe::runtime::node_main("test_listener", argc, argv, [](Node& node) {
//       // 1. setup: parameters first, then topics (the first topic seals the parameters)
//       const int warn_after = node.declare<int>("warn_after_s", 5, "s", 1, 60, "...");
//       auto moments = node.subscribe<msgs::MomentFrame>("moments", {.queue_capacity = 4});
//       // 2. run: one callback per frame until SIGINT/SIGTERM
//       return node.spin(moments, [&](const transport::Sample<msgs::MomentFrame>& s) { ... });
//       // 3. teardown: RAII when the lambda returns
//     });
//   }
//
// The node gets its name, parameters and remappings from the launcher (node_options.hpp), logs
// tagged with its name, stops cleanly on SIGINT/SIGTERM, keeps per-topic statistics (rate,
// capture-to-receipt latency p50/p99, drops from sequence gaps) and publishes them as
// msgs::NodeStatus on "/tofpipe/status/<name>" every status period.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <spdlog/logger.h>

#include "tofpipe/msgs/node_status.hpp"
#include "tofpipe/runtime/config_error.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#include "tofpipe/runtime/node_options.hpp"
#include "tofpipe/runtime/parameters.hpp"
#include "tofpipe/runtime/shutdown.hpp"
#include "tofpipe/runtime/topic_names.hpp"
#include "tofpipe/runtime/topic_statistics.hpp"
#include "tofpipe/transport/publisher.hpp"
#include "tofpipe/transport/subscriber.hpp"

namespace tofpipe::runtime {

/// Prefix of every node's status topic: "/tofpipe/status/<node name>".
inline constexpr std::string_view kNodeStatusTopicPrefix = "/tofpipe/status/";

/// A transport failure during setup; exit_code is kExitUnavailable when RouDi is not running.
class TransportFailure : public std::runtime_error {
 public:
  TransportFailure(const std::string& what, int exit_code)
      : std::runtime_error(what), exit_code_(exit_code) {}
  int exit_code() const noexcept { return exit_code_; }

 private:
  int exit_code_;
};

/// Thrown by Node::start() under --check-params once the parameters validated; node_main()
/// turns it into exit code 0.
struct ParametersChecked {};

namespace detail {
/// Book-keeping of one topic of this node (stable address: Input/Output point to it).
struct TopicEntry {
  std::string declared;
  std::string resolved;
  std::uint8_t direction = msgs::TopicStatistics::DIRECTION_SUBSCRIBE;
  TopicStatistics statistics;
  std::uint64_t published_total = 0;   // publish side
  std::uint64_t published_window = 0;  // publish side, since the last status
  std::uint64_t loan_failures = 0;     // publish side: counted as drops
  std::uint64_t layout_mismatches = 0;
};
}  // namespace detail

/// A subscribed topic. Hot path: take() is noexcept and allocation-free; it updates the topic's
/// statistics from the message header (header.sequence, header.stamp_capture_ns) when the type
/// has the common header, else from the transport's publish sequence. The drop count assumes one
/// publisher per topic (two interleaved sequences would read as restarts).
template <transport::Message M>
class Input {
 public:
  transport::Result<transport::Sample<M>> take() noexcept {
    auto sample = subscriber_.take();
    if (sample) {
      const auto now = static_cast<std::int64_t>(transport::monotonic_now_ns());
      if constexpr (requires(const M& m) {
                      m.header.stamp_capture_ns;
                      m.header.sequence;
                    }) {
        const M& message = *sample.value();
        entry_->statistics.on_receive(message.header.sequence,
                                      static_cast<std::int64_t>(message.header.stamp_capture_ns),
                                      now);
      } else {
        entry_->statistics.on_receive(sample.value().info().publish_sequence, 0, now);
      }
    } else if (sample.code() == transport::TransportError::layout_mismatch) {
      ++entry_->layout_mismatches;
    }
    return sample;
  }
  bool wait(std::chrono::nanoseconds timeout) noexcept {
    return subscriber_.wait_for_data(timeout);
  }
  const std::string& topic() const noexcept { return entry_->resolved; }
  transport::Subscriber<M>& subscriber() noexcept { return subscriber_; }

  Input(transport::Subscriber<M> subscriber, detail::TopicEntry* entry)
      : subscriber_(std::move(subscriber)), entry_(entry) {}

 private:
  transport::Subscriber<M> subscriber_;
  detail::TopicEntry* entry_;
};

/// An advertised topic: loan, write in place, publish (zero copy); counts what it publishes.
template <transport::Message M>
class Output {
 public:
  transport::Result<transport::Loan<M>> loan() noexcept {
    auto loan = publisher_.loan();
    if (!loan) ++entry_->loan_failures;
    return loan;
  }
  void publish(transport::Loan<M>&& loan) noexcept {
    publisher_.publish(std::move(loan));
    ++entry_->published_total;
    ++entry_->published_window;
  }
  const std::string& topic() const noexcept { return entry_->resolved; }
  bool has_subscribers() const noexcept { return publisher_.has_subscribers(); }

  Output(transport::Publisher<M> publisher, detail::TopicEntry* entry)
      : publisher_(std::move(publisher)), entry_(entry) {}

 private:
  transport::Publisher<M> publisher_;
  detail::TopicEntry* entry_;
};

class Node {
 public:
  /// Parses argv (node_options.hpp), creates the tagged logger, installs the signal handlers.
  /// Throws ConfigError on bad arguments.
  Node(std::string_view type, int argc, const char* const* argv);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const std::string& name() const noexcept { return options_.name; }
  const NodeOptions& options() const noexcept { return options_; }
  spdlog::logger& log() noexcept { return *logger_; }
  ParameterSet& parameters() noexcept { return parameters_; }

  // ---- setup: parameters (before any topic) -------------------------------------------------
  template <class T>
  T declare(std::string_view name, T default_value, std::string_view unit, T min_value, T max_value,
            std::string_view description) {
    return parameters_.declare<T>(name, default_value, unit, min_value, max_value, description);
  }
  bool declare_bool(std::string_view name, bool default_value, std::string_view description) {
    return parameters_.declare_bool(name, default_value, description);
  }
  std::string declare_string(std::string_view name, std::string_view default_value,
                             std::string_view description,
                             const std::vector<std::string>& choices = {}) {
    return parameters_.declare_string(name, default_value, description, choices);
  }

  // ---- setup: topics (declared name, remapped by the launch file) ----------------------------
  template <transport::Message M>
  Input<M> subscribe(std::string_view topic, transport::SubscriberOptions options = {}) {
    start();
    detail::TopicEntry* entry = add_topic(topic, msgs::TopicStatistics::DIRECTION_SUBSCRIBE);
    if (options.node_name.empty()) options.node_name = name();
    auto subscriber = transport::Subscriber<M>::create(entry->resolved, options);
    if (!subscriber) throw_transport_failure("subscribe to", entry->resolved, subscriber.error());
    return Input<M>(std::move(subscriber).value(), entry);
  }
  template <transport::Message M>
  Output<M> advertise(std::string_view topic, transport::PublisherOptions options = {}) {
    start();
    detail::TopicEntry* entry = add_topic(topic, msgs::TopicStatistics::DIRECTION_PUBLISH);
    if (options.node_name.empty()) options.node_name = name();
    auto publisher = transport::Publisher<M>::create(entry->resolved, options);
    if (!publisher) throw_transport_failure("advertise", entry->resolved, publisher.error());
    return Output<M>(std::move(publisher).value(), entry);
  }

  /// Seals the parameters (unknown ones → ConfigError), then, unless --check-params (which
  /// throws ParametersChecked) or --list-params, connects to RouDi (TransportFailure if it is not
  /// running, within 2 s) and advertises the status topic. Called by the first subscribe() or
  /// advertise(); call it yourself in a node without topics. Idempotent.
  void start();

  // ---- run -----------------------------------------------------------------------------------
  /// Calls on_sample(const transport::Sample<M>&) for every sample of `input` until shutdown.
  /// Returns the exit code (kExitOk, or kExitRuntimeFailure after set_error()).
  template <transport::Message M, class OnSample>
  int spin(Input<M>& input, OnSample&& on_sample) {
    set_running();
    while (!shutdown_requested()) {
      housekeeping();
      if (!input.wait(std::chrono::milliseconds(20))) continue;
      while (!shutdown_requested()) {
        auto sample = input.take();
        if (!sample) break;
        on_sample(sample.value());
        housekeeping();  // a consumer slower than its input never leaves this loop
      }
    }
    return finish();
  }
  /// Calls on_tick(tick) at `rate_hz` [Hz] (tick = 0, 1, ...) until shutdown. A tick that runs
  /// late is not made up for: the schedule skips ahead (a source never bursts).
  template <class OnTick>
  int spin_at(double rate_hz, OnTick&& on_tick) {
    if (!(rate_hz > 0.0 && rate_hz <= 1e6)) {
      throw ConfigError("node '" + name() + "': spin_at rate " + std::to_string(rate_hz) +
                        " Hz must be in (0, 1e6]");
    }
    set_running();
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / rate_hz));
    auto next = std::chrono::steady_clock::now();
    std::uint64_t tick = 0;
    while (!shutdown_requested()) {
      housekeeping();
      on_tick(tick++);
      next += period;
      const auto now = std::chrono::steady_clock::now();
      if (next < now) next = now;
      if (!sleep_until_or_shutdown(next)) break;
    }
    return finish();
  }

  /// Publishes NodeStatus when the status period has passed. spin()/spin_at() call it; a node
  /// with its own loop calls it once per iteration.
  void housekeeping();
  /// Marks the node as failed: NodeStatus state ERROR with this message; the exit code becomes
  /// kExitRuntimeFailure.
  void set_error(const std::string& message);
  /// A warning shown in NodeStatus.message (e.g. "layout mismatch on /x"); also logged.
  void set_message(const std::string& message);
  /// Called after each NodeStatus is published (e.g. a listener logging its statistics).
  void on_status(std::function<void(const msgs::NodeStatus&)> callback) {
    status_callback_ = std::move(callback);
  }
  /// Enters the RUNNING state (spin loops do it); publishes a first status at once.
  void set_running();
  /// Publishes a last STOPPING status and returns the exit code.
  int finish();

 private:
  detail::TopicEntry* add_topic(std::string_view declared, std::uint8_t direction);
  [[noreturn]] void throw_transport_failure(std::string_view what, const std::string& topic,
                                            const transport::Error& error);
  void publish_status(std::uint8_t state);

  NodeOptions options_;
  std::shared_ptr<spdlog::logger> logger_;
  ParameterSet parameters_;
  TopicRemap remap_;
  std::vector<std::unique_ptr<detail::TopicEntry>> topics_;
  std::unique_ptr<transport::Publisher<msgs::NodeStatus>> status_publisher_;
  std::function<void(const msgs::NodeStatus&)> status_callback_;
  std::chrono::steady_clock::time_point next_status_{};
  std::int64_t window_start_ns_ = 0;
  std::uint64_t status_sequence_ = 0;
  std::uint8_t state_ = msgs::NodeStatus::STATE_STARTING;
  std::string message_ = "ok";
  bool started_ = false;
  bool failed_ = false;
};

/// Runs `body` with a Node and maps every way out to an exit code: the body's return value;
/// ConfigError → kExitUsageError; TransportFailure → its code; ParametersChecked → kExitOk;
/// any other exception → kExitRuntimeFailure. Errors are logged tagged with the node's name.
int node_main(std::string_view type, int argc, char** argv, const std::function<int(Node&)>& body);

}  // namespace tofpipe::runtime
