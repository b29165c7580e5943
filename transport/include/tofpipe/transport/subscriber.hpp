// Zero-copy subscriber: take() hands out a read-only view of the chunk in shared memory; the
// chunk goes back to its pool when the Sample is destroyed. Nothing is copied.
//
//   auto sub = Subscriber<msgs::MomentFrame>::create("/camera0/moments", {.queue_capacity = 2});
//   if (sub->wait_for_data(100ms)) while (auto s = sub->take()) use(*s.value());
//
// A full queue drops its OLDEST sample (DISCARD_OLDEST_DATA); the publisher never waits.
// Each sample's ChunkInfo names its type; a sample whose name/version/layout hash differ from M's
// is released and take() returns layout_mismatch (mismatch_description() says what differs).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include "tofpipe/transport/chunk_info.hpp"
#include "tofpipe/transport/error.hpp"
#include "tofpipe/transport/message.hpp"

namespace tofpipe::transport {

struct SubscriberOptions {
  /// Samples queued before the oldest is dropped (1..256). Each queued or held sample holds one
  /// mempool chunk; budget it in config/roudi.toml.
  std::uint64_t queue_capacity = 2;
  /// Samples of the publisher's history to receive on connect (0 = only new ones).
  std::uint64_t history_request = 0;
  /// iceoryx node name (diagnostics only). Empty: the runtime name.
  std::string node_name{};
};

struct SubscriberStats {
  std::uint64_t received = 0;           ///< samples handed out by take()
  std::uint64_t layout_mismatches = 0;  ///< samples refused for a different layout
  std::uint64_t sequence_gaps = 0;      ///< samples lost, from gaps in ChunkInfo::publish_sequence
};

namespace detail {
/// Type-erased iceoryx subscriber (iceoryx headers stay in transport/src).
class SubscriberCore {
 public:
  /// `expected` == nullptr: accept every type (untyped reader).
  static Result<SubscriberCore> create(std::string_view topic, const TypeIdentity* expected,
                                       const SubscriberOptions& options);
  SubscriberCore(SubscriberCore&&) noexcept;
  SubscriberCore& operator=(SubscriberCore&&) noexcept;
  ~SubscriberCore();

  /// ok + payload/info, or no_data / layout_mismatch.
  TransportError take(const void*& payload, const ChunkInfo*& info) noexcept;
  void release(const void* payload) noexcept;
  /// Blocks until a sample is queued or the timeout passes (then false).
  bool wait_for_data(std::chrono::nanoseconds timeout) noexcept;
  bool has_data() const noexcept;
  /// True while at least one publisher is connected.
  bool connected() const noexcept;
  SubscriberStats stats() const noexcept;
  /// "topic /x carries MomentFrame v1 (hash 0x…, 123 bytes); this reader expects …"
  std::string mismatch_description() const;
  const std::string& topic() const noexcept;

 private:
  struct Impl;
  explicit SubscriberCore(std::unique_ptr<Impl> impl) noexcept;
  std::unique_ptr<Impl> impl_;
};
}  // namespace detail

/// A read-only view of one received sample in shared memory. Move-only; releasing it (or
/// destroying it) returns the chunk.
template <class M>
class Sample {
 public:
  Sample(Sample&& other) noexcept
      : core_(std::exchange(other.core_, nullptr)),
        payload_(std::exchange(other.payload_, nullptr)),
        info_(std::exchange(other.info_, nullptr)) {}
  Sample& operator=(Sample&& other) noexcept {
    if (this != &other) {
      release();
      core_ = std::exchange(other.core_, nullptr);
      payload_ = std::exchange(other.payload_, nullptr);
      info_ = std::exchange(other.info_, nullptr);
    }
    return *this;
  }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  ~Sample() { release(); }

  const M& get() const noexcept { return *payload_; }
  const M& operator*() const noexcept { return *payload_; }
  const M* operator->() const noexcept { return payload_; }
  /// The chunk's user header (type identity, publisher sequence and stamp).
  const ChunkInfo& info() const noexcept { return *info_; }
  bool valid() const noexcept { return payload_ != nullptr; }
  void release() noexcept {
    if (payload_ != nullptr) core_->release(payload_);
    payload_ = nullptr;
  }

  Sample(detail::SubscriberCore* core, const M* payload, const ChunkInfo* info) noexcept
      : core_(core), payload_(payload), info_(info) {}

 private:
  detail::SubscriberCore* core_ = nullptr;
  const M* payload_ = nullptr;
  const ChunkInfo* info_ = nullptr;
};

template <Message M>
class Subscriber {
 public:
  /// Setup: validates the topic and options and subscribes. Requires transport::init().
  static Result<Subscriber> create(std::string_view topic, const SubscriberOptions& options = {}) {
    static constexpr TypeIdentity kType = type_identity_of<M>();
    auto core = detail::SubscriberCore::create(topic, &kType, options);
    if (!core) return core.error();
    return Subscriber{std::move(core).value()};
  }

  /// Hot path: the oldest queued sample, or no_data / layout_mismatch.
  Result<Sample<M>> take() noexcept {
    const void* payload = nullptr;
    const ChunkInfo* info = nullptr;
    const TransportError error = core_->take(payload, info);
    if (error != TransportError::ok) return error;
    return Sample<M>{core_.get(), static_cast<const M*>(payload), info};
  }

  bool wait_for_data(std::chrono::nanoseconds timeout) noexcept {
    return core_->wait_for_data(timeout);
  }
  bool has_data() const noexcept { return core_->has_data(); }
  bool connected() const noexcept { return core_->connected(); }
  SubscriberStats stats() const noexcept { return core_->stats(); }
  std::string mismatch_description() const { return core_->mismatch_description(); }
  const std::string& topic() const noexcept { return core_->topic(); }

 private:
  explicit Subscriber(detail::SubscriberCore core)
      : core_(std::make_unique<detail::SubscriberCore>(std::move(core))) {}
  std::unique_ptr<detail::SubscriberCore> core_;
};

}  // namespace tofpipe::transport
