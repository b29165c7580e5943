// Zero-copy publisher: loan a chunk in shared memory, write the message in place, publish it.
//
//   auto pub = Publisher<msgs::MomentFrame>::create("/camera0/moments");   // setup
//   auto loan = pub->loan();                       // hot path, noexcept, no allocation
//   if (loan) { fill(*loan.value()); pub->publish(std::move(loan.value())); }
//
// Slow subscribers never block a publisher: it always uses iceoryx's DISCARD_OLDEST_DATA.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include "tofpipe/transport/error.hpp"
#include "tofpipe/transport/message.hpp"
#include "tofpipe/transport/runtime.hpp"

namespace tofpipe::transport {

struct PublisherOptions {
  /// Samples kept for subscribers that connect later and ask for history (0..16). Each kept
  /// sample holds one mempool chunk; budget it in config/roudi.toml. Frame topics: 0; latched
  /// state (CapturePlan, CameraInfo, NodeStatus): 1.
  std::uint64_t history_capacity = 0;
  /// iceoryx node name (diagnostics only). Empty: the runtime name.
  std::string node_name{};
};

struct PublisherStats {
  std::uint64_t published = 0;      ///< samples published
  std::uint64_t loan_failures = 0;  ///< loans refused (pool exhausted / too many held)
};

namespace detail {
/// Type-erased iceoryx publisher (iceoryx headers stay in transport/src).
class PublisherCore {
 public:
  static Result<PublisherCore> create(std::string_view topic, const TypeIdentity& type,
                                      const PublisherOptions& options);
  PublisherCore(PublisherCore&&) noexcept;
  PublisherCore& operator=(PublisherCore&&) noexcept;
  ~PublisherCore();

  /// Loans a chunk of the type's size; nullptr and loan_failed if none is free.
  void* loan(TransportError& error) noexcept;
  /// Publishes a loaned payload (fills the ChunkInfo's sequence and stamp).
  void publish(void* payload) noexcept;
  /// Returns an unpublished loan.
  void release(void* payload) noexcept;
  bool has_subscribers() const noexcept;
  PublisherStats stats() const noexcept;
  const std::string& topic() const noexcept;

 private:
  struct Impl;
  explicit PublisherCore(std::unique_ptr<Impl> impl) noexcept;
  std::unique_ptr<Impl> impl_;
};
}  // namespace detail

template <Message M>
class Publisher;

/// A loaned, not yet published chunk. Move-only; an unpublished loan is returned on destruction.
/// The memory is NOT zeroed (a VGA RawFrame is ~22 MB): write every field you publish.
template <Message M>
class Loan {
 public:
  Loan(Loan&& other) noexcept
      : core_(std::exchange(other.core_, nullptr)),
        payload_(std::exchange(other.payload_, nullptr)) {}
  Loan& operator=(Loan&& other) noexcept {
    if (this != &other) {
      reset();
      core_ = std::exchange(other.core_, nullptr);
      payload_ = std::exchange(other.payload_, nullptr);
    }
    return *this;
  }
  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;
  ~Loan() { reset(); }

  M& get() noexcept { return *payload_; }
  M& operator*() noexcept { return *payload_; }
  M* operator->() noexcept { return payload_; }
  bool valid() const noexcept { return payload_ != nullptr; }

 private:
  friend class Publisher<M>;
  Loan(detail::PublisherCore* core, M* payload) noexcept : core_(core), payload_(payload) {}
  void reset() noexcept {
    if (payload_ != nullptr) core_->release(payload_);
    payload_ = nullptr;
  }
  detail::PublisherCore* core_ = nullptr;
  M* payload_ = nullptr;
};

template <Message M>
class Publisher {
 public:
  /// Setup: validates the topic, checks that sizeof(M) fits the largest RouDi mempool
  /// (payload_too_large otherwise, instead of iceoryx's abort) and offers the topic.
  /// Requires transport::init().
  static Result<Publisher> create(std::string_view topic, const PublisherOptions& options = {}) {
    auto core = detail::PublisherCore::create(topic, type_identity_of<M>(), options);
    if (!core) return core.error();
    return Publisher{std::move(core).value()};
  }

  /// Hot path: a chunk to write in place, or loan_failed.
  Result<Loan<M>> loan() noexcept {
    TransportError error = TransportError::ok;
    void* payload = core_->loan(error);
    if (payload == nullptr) return error;
    return Loan<M>{core_.get(), static_cast<M*>(payload)};
  }

  /// Hot path: publishes the loan. If M starts with a common header (`header.stamp_publish_ns`),
  /// that stamp is set here.
  void publish(Loan<M>&& loan) noexcept {
    if (!loan.valid()) return;
    M* payload = std::exchange(loan.payload_, nullptr);
    if constexpr (requires { payload->header.stamp_publish_ns = std::uint64_t{}; }) {
      payload->header.stamp_publish_ns = monotonic_now_ns();
    }
    core_->publish(payload);
  }

  bool has_subscribers() const noexcept { return core_->has_subscribers(); }
  PublisherStats stats() const noexcept { return core_->stats(); }
  const std::string& topic() const noexcept { return core_->topic(); }

 private:
  explicit Publisher(detail::PublisherCore core)
      : core_(std::make_unique<detail::PublisherCore>(std::move(core))) {}
  // Heap-held so Loan's back pointer survives moves of the Publisher.
  std::unique_ptr<detail::PublisherCore> core_;
};

}  // namespace tofpipe::transport
