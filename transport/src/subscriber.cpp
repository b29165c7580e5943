// Type-erased zero-copy subscriber over iox::popo::UntypedSubscriber, with a one-entry WaitSet
// for blocking waits, layout checks against the chunk's ChunkInfo, and drop counting from gaps in
// each publisher's ChunkInfo::publish_sequence.
#include "tofpipe/transport/subscriber.hpp"

#include <array>
#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "iceoryx_posh/mepoo/chunk_header.hpp"
#include "iceoryx_posh/popo/untyped_subscriber.hpp"
#include "iceoryx_posh/popo/wait_set.hpp"
#include "iox_service.hpp"
#include "tofpipe/transport/runtime.hpp"

namespace tofpipe::transport::detail {
namespace {

// Publishers tracked per subscriber for gap counting (a topic rarely has more than one).
constexpr std::size_t kMaxTrackedPublishers = 8;

struct PublisherTrack {
  std::uint64_t publisher_id = 0;
  std::uint64_t last_sequence = 0;
  bool used = false;
};

}  // namespace

struct SubscriberCore::Impl {
  Impl(const iox::capro::ServiceDescription& service, const iox::popo::SubscriberOptions& options)
      : subscriber(service, options) {}
  iox::popo::UntypedSubscriber subscriber;
  iox::popo::WaitSet<1> waitset;
  std::string topic;
  bool typed = false;
  TypeIdentity expected;
  char expected_name[kMaxTypeNameLength + 1] = {};
  SubscriberStats stats;
  std::array<PublisherTrack, kMaxTrackedPublishers> tracks{};
  std::size_t next_track = 0;
  bool have_mismatch = false;
  ChunkInfo last_mismatch{};
  std::uint32_t last_mismatch_user_header_size = 0;

  void count_gap(const ChunkInfo& info) noexcept {
    for (auto& track : tracks) {
      if (track.used && track.publisher_id == info.publisher_id) {
        if (info.publish_sequence > track.last_sequence) {
          stats.sequence_gaps += info.publish_sequence - track.last_sequence - 1;
          track.last_sequence = info.publish_sequence;
        }
        return;
      }
    }
    // First sample of this publisher: what came before our subscription is not a drop.
    PublisherTrack& slot = tracks[next_track];
    next_track = (next_track + 1) % tracks.size();
    slot = PublisherTrack{info.publisher_id, info.publish_sequence, true};
  }
};

SubscriberCore::SubscriberCore(std::unique_ptr<Impl> impl) noexcept : impl_(std::move(impl)) {}
SubscriberCore::SubscriberCore(SubscriberCore&&) noexcept = default;
SubscriberCore& SubscriberCore::operator=(SubscriberCore&&) noexcept = default;
SubscriberCore::~SubscriberCore() = default;

Result<SubscriberCore> SubscriberCore::create(std::string_view topic, const TypeIdentity* expected,
                                              const SubscriberOptions& options) {
  if (!initialized()) {
    return Error{TransportError::runtime_not_initialized,
                 "call tofpipe::transport::init() before creating the subscriber of '" +
                     std::string{topic} + "'"};
  }
  auto service = topic_to_service(topic);
  if (!service) return service.error();
  if (options.queue_capacity < 1 || options.queue_capacity > iox::MAX_SUBSCRIBER_QUEUE_CAPACITY) {
    return Error{TransportError::invalid_options,
                 "queue_capacity " + std::to_string(options.queue_capacity) + " of '" +
                     std::string{topic} + "' must be 1.." +
                     std::to_string(iox::MAX_SUBSCRIBER_QUEUE_CAPACITY)};
  }
  if (options.history_request > iox::MAX_PUBLISHER_HISTORY) {
    return Error{TransportError::invalid_options, "history_request " +
                                                      std::to_string(options.history_request) +
                                                      " of '" + std::string{topic} + "' exceeds " +
                                                      std::to_string(iox::MAX_PUBLISHER_HISTORY)};
  }
  iox::popo::SubscriberOptions iox_options;
  iox_options.queueCapacity = options.queue_capacity;
  iox_options.historyRequest = options.history_request;
  iox_options.nodeName = to_node_name(options.node_name.empty() ? app_name() : options.node_name);
  iox_options.subscribeOnCreate = true;
  // Full queue: drop the oldest sample, never block the publisher.
  iox_options.queueFullPolicy = iox::popo::QueueFullPolicy::DISCARD_OLDEST_DATA;
  iox_options.requiresPublisherHistorySupport = false;

  auto impl = std::make_unique<Impl>(to_service_description(service.value()), iox_options);
  impl->topic = std::string{topic};
  if (expected != nullptr) {
    impl->typed = true;
    impl->expected = *expected;
    const std::size_t n = std::min(expected->name.size(), kMaxTypeNameLength);
    std::memcpy(impl->expected_name, expected->name.data(), n);
    impl->expected.name = std::string_view{impl->expected_name, n};
  }
  auto attached = impl->waitset.attachState(impl->subscriber, iox::popo::SubscriberState::HAS_DATA);
  if (attached.has_error()) {
    return Error{TransportError::invalid_options,
                 "cannot attach the subscriber of '" + std::string{topic} +
                     "' to a WaitSet (too many condition variables in RouDi?)"};
  }
  return SubscriberCore{std::move(impl)};
}

TransportError SubscriberCore::take(const void*& payload, const ChunkInfo*& info) noexcept {
  auto chunk = impl_->subscriber.take();
  if (chunk.has_error()) {
    return chunk.get_error() == iox::popo::ChunkReceiveResult::NO_CHUNK_AVAILABLE
               ? TransportError::no_data
               : TransportError::too_many_held;
  }
  const void* user_payload = chunk.value();
  const auto* header = iox::mepoo::ChunkHeader::fromUserPayload(user_payload);
  const auto* chunk_info = static_cast<const ChunkInfo*>(header->userHeader());
  const bool tofpipe_chunk = header->userHeaderSize() == sizeof(ChunkInfo) &&
                             chunk_info->chunk_info_version == kChunkInfoVersion &&
                             header->userPayloadSize() == chunk_info->payload_size;
  bool matches = tofpipe_chunk;
  if (matches && impl_->typed) {
    const std::size_t name_length = strnlen(chunk_info->type_name, kMaxTypeNameLength + 1);
    matches = std::string_view{chunk_info->type_name, name_length} == impl_->expected.name &&
              chunk_info->type_version == impl_->expected.version &&
              chunk_info->layout_hash == impl_->expected.layout_hash &&
              chunk_info->payload_size == impl_->expected.size;
  }
  if (!matches) {
    impl_->have_mismatch = true;
    impl_->last_mismatch_user_header_size = header->userHeaderSize();
    if (header->userHeaderSize() == sizeof(ChunkInfo)) {
      std::memcpy(&impl_->last_mismatch, chunk_info, sizeof(ChunkInfo));
      impl_->last_mismatch.type_name[kMaxTypeNameLength] = '\0';
    } else {
      std::memset(&impl_->last_mismatch, 0, sizeof(ChunkInfo));
    }
    ++impl_->stats.layout_mismatches;
    impl_->subscriber.release(user_payload);
    return TransportError::layout_mismatch;
  }
  impl_->count_gap(*chunk_info);
  ++impl_->stats.received;
  payload = user_payload;
  info = chunk_info;
  return TransportError::ok;
}

void SubscriberCore::release(const void* payload) noexcept {
  impl_->subscriber.release(payload);
}

bool SubscriberCore::wait_for_data(std::chrono::nanoseconds timeout) noexcept {
  if (impl_->subscriber.hasData()) return true;
  (void)impl_->waitset.timedWait(iox::units::Duration::fromNanoseconds(
      static_cast<unsigned long long>(std::max<std::int64_t>(timeout.count(), 0))));
  return impl_->subscriber.hasData();
}

bool SubscriberCore::has_data() const noexcept {
  return impl_->subscriber.hasData();
}

bool SubscriberCore::connected() const noexcept {
  // SUBSCRIBED: a publisher offers the topic; WAIT_FOR_OFFER: none does (yet / anymore).
  return impl_->subscriber.getSubscriptionState() == iox::SubscribeState::SUBSCRIBED;
}

SubscriberStats SubscriberCore::stats() const noexcept {
  return impl_->stats;
}

std::string SubscriberCore::mismatch_description() const {
  if (!impl_->have_mismatch) return {};
  const ChunkInfo& got = impl_->last_mismatch;
  char text[512];
  if (impl_->last_mismatch_user_header_size != sizeof(ChunkInfo) ||
      got.chunk_info_version != kChunkInfoVersion) {
    std::snprintf(text, sizeof(text),
                  "topic %s carries chunks without a tofpipe ChunkInfo header (user header %u "
                  "bytes, expected %zu): not published by tofpipe::transport %u",
                  impl_->topic.c_str(), impl_->last_mismatch_user_header_size, sizeof(ChunkInfo),
                  kChunkInfoVersion);
    return text;
  }
  if (!impl_->typed) {
    std::snprintf(text, sizeof(text), "topic %s carries an inconsistent chunk (%s)",
                  impl_->topic.c_str(), got.type_name);
    return text;
  }
  std::snprintf(text, sizeof(text),
                "topic %s carries %s v%u (layout hash 0x%016" PRIx64 ", %" PRIu64
                " bytes); this reader expects %s v%u (layout hash 0x%016" PRIx64 ", %" PRIu64
                " bytes): rebuild the publisher and the subscriber from the same msgs/",
                impl_->topic.c_str(), got.type_name, got.type_version, got.layout_hash,
                got.payload_size, impl_->expected_name, impl_->expected.version,
                impl_->expected.layout_hash, impl_->expected.size);
  return text;
}

const std::string& SubscriberCore::topic() const noexcept {
  return impl_->topic;
}

}  // namespace tofpipe::transport::detail
