#include "tofpipe/runtime/node.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstring>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "tofpipe/msgs/fixed_string.hpp"
#include "tofpipe/runtime/clock.hpp"
#include "tofpipe/runtime/logging.hpp"
#include "tofpipe/transport/runtime.hpp"

namespace tofpipe::runtime {

Node::Node(std::string_view type, int argc, const char* const* argv)
    : options_(parse_node_arguments(type, argc, argv)) {
  logger_ = make_node_logger(options_.name, options_.log_level);
  install_shutdown_handlers();
  parameters_ = ParameterSet(options_.name, options_.origin, options_.params);
  remap_ = TopicRemap(options_.remap, options_.origin);
}

Node::~Node() = default;

void Node::start() {
  if (started_) return;
  parameters_.seal();
  if (options_.list_params) {
    for (const auto& d : parameters_.declarations()) {
      std::printf("%s (%s%s%s) = %s  default %s %s  %s\n", d.name.c_str(), d.type.c_str(),
                  d.unit.empty() ? "" : ", ", d.unit.c_str(), d.value.c_str(),
                  d.default_value.c_str(), d.range.c_str(), d.description.c_str());
    }
    throw ParametersChecked{};
  }
  if (options_.check_only) throw ParametersChecked{};
  started_ = true;

  // Unique per live process: a restarted node registers afresh while RouDi still cleans up
  // the previous instance.
  transport::InitOptions init;
  init.app_name = fmt::format("{}_{}", options_.name, ::getpid());
  const transport::Status status = transport::init(init);
  if (!status.ok()) {
    throw TransportFailure(
        fmt::format("node '{}': cannot connect to RouDi: {}", name(), status.message()),
        status.code() == transport::TransportError::roudi_not_running ? kExitUnavailable
                                                                      : kExitRuntimeFailure);
  }
  auto publisher = transport::Publisher<msgs::NodeStatus>::create(
      std::string(kNodeStatusTopicPrefix) + name(),
      transport::PublisherOptions{.history_capacity = 1, .node_name = name()});
  if (!publisher) {
    throw_transport_failure("advertise", std::string(kNodeStatusTopicPrefix) + name(),
                            publisher.error());
  }
  status_publisher_ =
      std::make_unique<transport::Publisher<msgs::NodeStatus>>(std::move(publisher).value());
  window_start_ns_ = now_ns();
  logger_->debug("connected to RouDi as {}", init.app_name);
}

detail::TopicEntry* Node::add_topic(std::string_view declared, std::uint8_t direction) {
  if (topics_.size() >= msgs::NodeStatus::MAX_TOPICS_PER_NODE) {
    throw ConfigError(fmt::format("node '{}': more than {} topics (NodeStatus holds {})", name(),
                                  msgs::NodeStatus::MAX_TOPICS_PER_NODE,
                                  msgs::NodeStatus::MAX_TOPICS_PER_NODE));
  }
  auto entry = std::make_unique<detail::TopicEntry>();
  entry->declared = std::string(declared);
  entry->resolved = remap_.resolve(declared);
  validate_topic_name(entry->resolved, options_.origin,
                      fmt::format("node '{}': topic '{}' resolves to", name(), declared));
  entry->direction = direction;
  entry->statistics = TopicStatistics(now_ns());
  topics_.push_back(std::move(entry));
  logger_->info(
      "{} {}{}",
      direction == msgs::TopicStatistics::DIRECTION_PUBLISH ? "publishes" : "subscribes to",
      topics_.back()->resolved,
      topics_.back()->resolved == "/" + topics_.back()->declared
          ? ""
          : fmt::format(" (declared as '{}')", declared));
  return topics_.back().get();
}

void Node::throw_transport_failure(std::string_view what, const std::string& topic,
                                   const transport::Error& error) {
  throw TransportFailure(
      fmt::format("node '{}': cannot {} {}: {}", name(), what, topic, error.message()),
      error.code == transport::TransportError::roudi_not_running ? kExitUnavailable
                                                                 : kExitRuntimeFailure);
}

void Node::set_running() {
  start();
  if (state_ == msgs::NodeStatus::STATE_RUNNING || state_ == msgs::NodeStatus::STATE_ERROR) return;
  state_ = msgs::NodeStatus::STATE_RUNNING;
  logger_->info("running");
  publish_status(state_);
}

void Node::housekeeping() {
  if (status_publisher_ == nullptr) return;
  if (std::chrono::steady_clock::now() < next_status_) return;
  publish_status(state_);
}

void Node::set_error(const std::string& message) {
  failed_ = true;
  state_ = msgs::NodeStatus::STATE_ERROR;
  message_ = message;
  logger_->error("{}", message);
  if (status_publisher_ != nullptr) publish_status(state_);
}

void Node::set_message(const std::string& message) {
  if (message == message_) return;
  message_ = message;
  logger_->warn("{}", message);
}

void Node::publish_status(std::uint8_t state) {
  next_status_ = std::chrono::steady_clock::now() +
                 std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                     std::chrono::duration<double>(options_.status_period_s));
  const std::int64_t now = now_ns();
  const double window_s = std::max(1e-9, static_cast<double>(now - window_start_ns_) * 1e-9);
  window_start_ns_ = now;
  auto loan = status_publisher_->loan();
  if (!loan) return;  // the pool is exhausted; try again next period
  msgs::NodeStatus& s = *loan.value();
  s = msgs::NodeStatus{};
  s.header.stamp_capture_ns = static_cast<std::uint64_t>(now);
  s.header.sequence = status_sequence_++;
  msgs::set_string(s.node_name, name());
  s.pid = static_cast<std::int32_t>(::getpid());
  s.state = state;
  s.topic_count = static_cast<std::uint32_t>(topics_.size());
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    detail::TopicEntry& entry = *topics_[i];
    msgs::TopicStatistics& t = s.topics[i];
    msgs::set_string(t.topic, entry.resolved);
    t.direction = entry.direction;
    if (entry.direction == msgs::TopicStatistics::DIRECTION_PUBLISH) {
      t.rate_hz = static_cast<double>(entry.published_window) / window_s;
      t.messages = entry.published_total;
      t.drops = entry.loan_failures;
      entry.published_window = 0;
    } else {
      const TopicStatisticsSnapshot snap = entry.statistics.snapshot(now);
      t.rate_hz = snap.rate_hz;
      t.latency_p50_ms = snap.latency_p50_us * 1e-3;
      t.latency_p99_ms = snap.latency_p99_us * 1e-3;
      t.messages = snap.received_total;
      t.drops = snap.dropped_total;
    }
  }
  msgs::set_string(s.message, message_);
  const msgs::NodeStatus copy_for_callback = s;  // 2.7 kB, once per status period
  status_publisher_->publish(std::move(loan.value()));
  if (status_callback_) status_callback_(copy_for_callback);
}

int Node::finish() {
  if (status_publisher_ != nullptr) {
    publish_status(failed_ ? msgs::NodeStatus::STATE_ERROR : msgs::NodeStatus::STATE_STOPPING);
  }
  const int sig = shutdown_signal();
  logger_->info("stopping{}", sig != 0 ? fmt::format(" ({})", ::strsignal(sig)) : "");
  return failed_ ? kExitRuntimeFailure : kExitOk;
}

int node_main(std::string_view type, int argc, char** argv, const std::function<int(Node&)>& body) {
  std::unique_ptr<Node> node;
  auto report = [&](const std::string& text) {
    if (node != nullptr) {
      node->log().error("{}", text);
    } else {
      std::fprintf(stderr, "tofpipe_node_%.*s: %s\n", static_cast<int>(type.size()), type.data(),
                   text.c_str());
    }
  };
  try {
    node = std::make_unique<Node>(type, argc, argv);
    return body(*node);
  } catch (const ParametersChecked&) {
    return kExitOk;
  } catch (const ConfigError& e) {
    report(e.what());
    return kExitUsageError;
  } catch (const TransportFailure& e) {
    report(e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    report(fmt::format("fatal: {}", e.what()));
    return kExitRuntimeFailure;
  }
}

}  // namespace tofpipe::runtime
