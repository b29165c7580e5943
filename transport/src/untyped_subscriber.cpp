// The type-agnostic reader behind `tofpipe topic hz|echo`.
#include "tofpipe/transport/untyped_subscriber.hpp"

namespace tofpipe::transport {

const msgs::MessageTypeInfo* UntypedSample::type() const noexcept {
  const msgs::MessageTypeInfo* info = msgs::find_message_type(sample_.info().name());
  if (info == nullptr) return nullptr;
  const ChunkInfo& chunk = sample_.info();
  if (info->version != chunk.type_version || info->layout_hash != chunk.layout_hash ||
      info->size != chunk.payload_size) {
    return nullptr;
  }
  return info;
}

const msgs::Header* UntypedSample::header() const noexcept {
  const msgs::MessageTypeInfo* info = type();
  if (info == nullptr || !info->has_header) return nullptr;
  // The registry guarantees `Header header` is the first field (offset 0) of this type.
  return static_cast<const msgs::Header*>(data());
}

Result<UntypedSubscriber> UntypedSubscriber::create(std::string_view topic,
                                                    const SubscriberOptions& options) {
  auto core = detail::SubscriberCore::create(topic, nullptr, options);
  if (!core) return core.error();
  return UntypedSubscriber{std::move(core).value()};
}

Result<UntypedSample> UntypedSubscriber::take() noexcept {
  const void* payload = nullptr;
  const ChunkInfo* info = nullptr;
  const TransportError error = core_->take(payload, info);
  if (error != TransportError::ok) return error;
  return UntypedSample{
      Sample<unsigned char>{core_.get(), static_cast<const unsigned char*>(payload), info}};
}

}  // namespace tofpipe::transport
