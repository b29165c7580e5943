// Topic discovery through iceoryx 2.0's ServiceDiscovery (a subscriber to RouDi's service
// registry). The registry arrives asynchronously after the ServiceDiscovery subscribes, so the
// search is repeated for a short while.
#include "tofpipe/transport/discovery.hpp"

#include <algorithm>
#include <set>
#include <thread>

#include "iceoryx_posh/runtime/service_discovery.hpp"
#include "iox_service.hpp"
#include "tofpipe/transport/runtime.hpp"
#include "tofpipe/transport/untyped_subscriber.hpp"

namespace tofpipe::transport {

Result<std::vector<TopicInfo>> list_topics() {
  if (!initialized()) {
    return Error{TransportError::runtime_not_initialized,
                 "call transport::init() before list_topics()"};
  }
  iox::runtime::ServiceDiscovery discovery;
  std::set<std::string> names;
  const auto instance = detail::to_id_string(std::string{kServiceInstance});
  const auto event = detail::to_id_string(std::string{kServiceEvent});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds{300};
  do {
    discovery.findService(
        iox::cxx::nullopt, instance, event,
        [&](const iox::capro::ServiceDescription& service) {
          names.insert(std::string{service.getServiceIDString().c_str()});
        },
        iox::popo::MessagingPattern::PUB_SUB);
    if (!names.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds{20});
  } while (std::chrono::steady_clock::now() < deadline);
  std::vector<TopicInfo> topics;
  for (const auto& name : names) topics.push_back(TopicInfo{name});
  return topics;
}

Result<ChunkInfo> peek_topic(const std::string& topic, std::chrono::milliseconds timeout) {
  SubscriberOptions options;
  options.queue_capacity = 1;
  options.history_request = 1;
  auto subscriber = UntypedSubscriber::create(topic, options);
  if (!subscriber) return subscriber.error();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds{0}) break;
    if (subscriber->wait_for_data(left)) {
      auto sample = subscriber->take();
      if (sample) return sample->info();
    }
  }
  return Error{TransportError::timeout,
               "no sample on '" + topic + "' within " + std::to_string(timeout.count()) + " ms"};
}

}  // namespace tofpipe::transport
