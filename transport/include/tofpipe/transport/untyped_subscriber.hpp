// A subscriber for any message type, for `tofpipe topic hz|echo`: it reads each sample's
// ChunkInfo (type name, version, layout hash, publisher sequence) and, when the type is in the
// generated registry with a matching hash and starts with the common header, that header.
// Payload bytes are never copied.
#pragma once

#include <chrono>
#include <memory>
#include <string_view>

#include "tofpipe/msgs/header.hpp"
#include "tofpipe/msgs/registry.hpp"
#include "tofpipe/transport/subscriber.hpp"

namespace tofpipe::transport {

class UntypedSample {
 public:
  explicit UntypedSample(Sample<unsigned char>&& sample) noexcept : sample_(std::move(sample)) {}

  const void* data() const noexcept { return &*sample_; }
  std::uint64_t size() const noexcept { return sample_.info().payload_size; }
  const ChunkInfo& info() const noexcept { return sample_.info(); }
  /// The registry entry of this sample's type if name, version and layout hash all match one;
  /// nullptr otherwise (an unknown or differently laid-out type).
  const msgs::MessageTypeInfo* type() const noexcept;
  /// The common header if type() is known and starts with one; nullptr otherwise.
  const msgs::Header* header() const noexcept;
  void release() noexcept { sample_.release(); }

 private:
  Sample<unsigned char> sample_;
};

class UntypedSubscriber {
 public:
  static Result<UntypedSubscriber> create(std::string_view topic,
                                          const SubscriberOptions& options = {});
  Result<UntypedSample> take() noexcept;
  bool wait_for_data(std::chrono::nanoseconds timeout) noexcept {
    return core_->wait_for_data(timeout);
  }
  bool has_data() const noexcept { return core_->has_data(); }
  bool connected() const noexcept { return core_->connected(); }
  SubscriberStats stats() const noexcept { return core_->stats(); }
  const std::string& topic() const noexcept { return core_->topic(); }

 private:
  explicit UntypedSubscriber(detail::SubscriberCore core)
      : core_(std::make_unique<detail::SubscriberCore>(std::move(core))) {}
  std::unique_ptr<detail::SubscriberCore> core_;
};

}  // namespace tofpipe::transport
