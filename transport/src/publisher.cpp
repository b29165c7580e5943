// Type-erased zero-copy publisher over iox::popo::UntypedPublisher. Every chunk carries a
// ChunkInfo user header (type identity, sequence, stamp) in front of the payload.
#include "tofpipe/transport/publisher.hpp"

#include <unistd.h>

#include <atomic>
#include <cstring>

#include "iceoryx_posh/mepoo/chunk_header.hpp"
#include "iceoryx_posh/popo/untyped_publisher.hpp"
#include "iox_service.hpp"
#include "live_mempools.hpp"
#include "tofpipe/transport/chunk_info.hpp"
#include "tofpipe/transport/roudi_config.hpp"
#include "tofpipe/transport/runtime.hpp"

namespace tofpipe::transport::detail {

struct PublisherCore::Impl {
  Impl(const iox::capro::ServiceDescription& service, const iox::popo::PublisherOptions& options)
      : publisher(service, options) {}
  iox::popo::UntypedPublisher publisher;
  std::string topic;
  TypeIdentity type;
  ChunkInfo info_template{};
  std::uint64_t next_sequence = 0;
  std::uint32_t outstanding_loans = 0;  // loaned, neither published nor released
  PublisherStats stats;
};

PublisherCore::PublisherCore(std::unique_ptr<Impl> impl) noexcept : impl_(std::move(impl)) {}
PublisherCore::PublisherCore(PublisherCore&&) noexcept = default;
PublisherCore& PublisherCore::operator=(PublisherCore&&) noexcept = default;
PublisherCore::~PublisherCore() = default;

Result<PublisherCore> PublisherCore::create(std::string_view topic, const TypeIdentity& type,
                                            const PublisherOptions& options) {
  if (!initialized()) {
    return Error{TransportError::runtime_not_initialized,
                 "call tofpipe::transport::init() before creating the publisher of '" +
                     std::string{topic} + "'"};
  }
  auto service = topic_to_service(topic);
  if (!service) return service.error();
  if (type.name.size() > kMaxTypeNameLength) {
    return Error{TransportError::invalid_options,
                 "message type name '" + std::string{type.name} + "' is longer than " +
                     std::to_string(kMaxTypeNameLength) + " chars"};
  }
  if (options.history_capacity > iox::MAX_PUBLISHER_HISTORY) {
    return Error{TransportError::invalid_options,
                 "history_capacity " + std::to_string(options.history_capacity) + " of '" +
                     std::string{topic} + "' exceeds iceoryx's limit " +
                     std::to_string(iox::MAX_PUBLISHER_HISTORY)};
  }
  // RouDi's live mempools (introspection) are the truth; the toml is the fallback when RouDi
  // did not publish them within the probe's timeout.
  const RoudiConfig& config = active_roudi_config();
  const std::uint64_t live_largest = live_largest_chunk_size(std::chrono::milliseconds{1600});
  RoudiConfig live;
  live.path = "RouDi's MemPool introspection";
  live.mempools.push_back({live_largest, 1});
  const RoudiConfig& limit = live_largest > 0 ? live : config;
  if (!limit.payload_fits(type.size, type.alignment)) {
    std::string detail = std::string{type.name} + " (" + std::to_string(type.size) +
                         " bytes + chunk headers) does not fit the largest mempool (" +
                         std::to_string(limit.largest_chunk_size()) + " bytes) of " + limit.path +
                         "; topic '" + std::string{topic} + "'. Add a larger [[segment.mempool]]";
    if (live_largest > 0 && live_largest != config.largest_chunk_size()) {
      detail += ". Note: " + config.path + " says the largest pool is " +
                std::to_string(config.largest_chunk_size()) +
                " bytes; was iox-roudi started with another config? Start it with `iox-roudi -c " +
                config.path + "` or use `tofpipe launch`";
    } else {
      detail += " to " + config.path;
    }
    return Error{TransportError::payload_too_large, detail + "."};
  }

  iox::popo::PublisherOptions iox_options;
  iox_options.historyCapacity = options.history_capacity;
  iox_options.nodeName = to_node_name(options.node_name.empty() ? app_name() : options.node_name);
  iox_options.offerOnCreate = true;
  // A slow subscriber loses its oldest samples; the publisher never waits.
  iox_options.subscriberTooSlowPolicy = iox::popo::ConsumerTooSlowPolicy::DISCARD_OLDEST_DATA;

  auto impl = std::make_unique<Impl>(to_service_description(service.value()), iox_options);
  impl->topic = std::string{topic};
  impl->type = type;
  std::memset(&impl->info_template, 0, sizeof(ChunkInfo));
  std::memcpy(impl->info_template.type_name, type.name.data(), type.name.size());
  impl->info_template.type_version = type.version;
  impl->info_template.chunk_info_version = kChunkInfoVersion;
  impl->info_template.layout_hash = type.layout_hash;
  impl->info_template.payload_size = type.size;
  static std::atomic<std::uint64_t> publishers_in_process{0};
  impl->info_template.publisher_id =
      (static_cast<std::uint64_t>(::getpid()) << 20) | (publishers_in_process++ & 0xFFFFF);
  return PublisherCore{std::move(impl)};
}

void* PublisherCore::loan(TransportError& error) noexcept {
  // iceoryx allows MAX_CHUNKS_ALLOCATED_PER_PUBLISHER_SIMULTANEOUSLY open loans; refuse the next
  // one here rather than rely on iceoryx's error handler.
  if (impl_->outstanding_loans >= iox::MAX_CHUNKS_ALLOCATED_PER_PUBLISHER_SIMULTANEOUSLY) {
    ++impl_->stats.loan_failures;
    error = TransportError::loan_failed;
    return nullptr;
  }
  auto chunk = impl_->publisher.loan(static_cast<std::uint32_t>(impl_->type.size),
                                     static_cast<std::uint32_t>(impl_->type.alignment),
                                     sizeof(ChunkInfo), alignof(ChunkInfo));
  if (chunk.has_error()) {
    ++impl_->stats.loan_failures;
    error = TransportError::loan_failed;
    return nullptr;
  }
  ++impl_->outstanding_loans;
  void* payload = chunk.value();
  auto* info =
      static_cast<ChunkInfo*>(iox::mepoo::ChunkHeader::fromUserPayload(payload)->userHeader());
  std::memcpy(info, &impl_->info_template, sizeof(ChunkInfo));
  error = TransportError::ok;
  return payload;
}

void PublisherCore::publish(void* payload) noexcept {
  auto* info =
      static_cast<ChunkInfo*>(iox::mepoo::ChunkHeader::fromUserPayload(payload)->userHeader());
  info->publish_sequence = impl_->next_sequence++;
  info->stamp_publish_ns = monotonic_now_ns();
  impl_->publisher.publish(payload);
  --impl_->outstanding_loans;
  ++impl_->stats.published;
}

void PublisherCore::release(void* payload) noexcept {
  impl_->publisher.release(payload);
  --impl_->outstanding_loans;
}

bool PublisherCore::has_subscribers() const noexcept {
  return impl_->publisher.hasSubscribers();
}

PublisherStats PublisherCore::stats() const noexcept {
  return impl_->stats;
}

const std::string& PublisherCore::topic() const noexcept {
  return impl_->topic;
}

}  // namespace tofpipe::transport::detail
