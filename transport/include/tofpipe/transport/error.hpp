// Transport errors: returned, never thrown (house rule). Hot paths (loan, publish, take) return
// only the code; setup calls (create, init, RouDi control) add a human-readable detail.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

namespace tofpipe::transport {

enum class TransportError : std::uint8_t {
  ok = 0,
  roudi_not_running = 1,    ///< no iox-roudi answers on its unix domain socket
  runtime_not_initialized,  ///< transport::init() was not called (or failed) in this process
  runtime_init_failed,      ///< PoshRuntime registration failed
  invalid_topic_name,       ///< empty, not starting with '/', too long (> 100 chars) or bad chars
  invalid_options,          ///< queue depth / history out of iceoryx's limits
  payload_too_large,        ///< the message does not fit the largest RouDi mempool chunk
  loan_failed,              ///< mempool exhausted or too many chunks held by this publisher
  no_data,                  ///< take(): nothing in the queue (not an error condition)
  layout_mismatch,          ///< the sample's name / version / layout hash differ from the reader's
  timeout,                  ///< a wait ran out
  config_error,             ///< the RouDi toml could not be read or parsed
  spawn_failed,             ///< could not start iox-roudi
  io_error,                 ///< a system call failed
  too_many_held,  ///< take(): this subscriber already holds the most samples iceoryx allows
};

constexpr std::string_view to_string(TransportError e) noexcept {
  switch (e) {
    case TransportError::ok:
      return "ok";
    case TransportError::roudi_not_running:
      return "roudi_not_running";
    case TransportError::runtime_not_initialized:
      return "runtime_not_initialized";
    case TransportError::runtime_init_failed:
      return "runtime_init_failed";
    case TransportError::invalid_topic_name:
      return "invalid_topic_name";
    case TransportError::invalid_options:
      return "invalid_options";
    case TransportError::payload_too_large:
      return "payload_too_large";
    case TransportError::loan_failed:
      return "loan_failed";
    case TransportError::no_data:
      return "no_data";
    case TransportError::layout_mismatch:
      return "layout_mismatch";
    case TransportError::timeout:
      return "timeout";
    case TransportError::config_error:
      return "config_error";
    case TransportError::spawn_failed:
      return "spawn_failed";
    case TransportError::io_error:
      return "io_error";
    case TransportError::too_many_held:
      return "too_many_held";
  }
  return "unknown";
}

/// An error code plus (on setup paths) a sentence saying what went wrong and how to fix it.
struct Error {
  TransportError code = TransportError::ok;
  std::string detail{};  ///< empty on hot paths (no allocation)

  /// "roudi_not_running: iox-roudi is not running; start it with ..."
  std::string message() const {
    std::string text{to_string(code)};
    if (!detail.empty()) text += ": " + detail;
    return text;
  }
};

/// Either a value or an Error (a small std::expected stand-in; g++ 12 in C++20 mode lacks it).
template <class T>
class Result {
 public:
  Result(T value) noexcept(std::is_nothrow_move_constructible_v<T>)  // NOLINT: implicit by design
      : state_(std::in_place_index<0>, std::move(value)) {}
  Result(Error error) noexcept : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT
  Result(TransportError code) noexcept
      : state_(std::in_place_index<1>, Error{code, {}}) {}  // NOLINT

  bool has_value() const noexcept { return state_.index() == 0; }
  explicit operator bool() const noexcept { return has_value(); }

  T& value() & noexcept { return *std::get_if<0>(&state_); }
  const T& value() const& noexcept { return *std::get_if<0>(&state_); }
  T&& value() && noexcept { return std::move(*std::get_if<0>(&state_)); }
  T& operator*() & noexcept { return value(); }
  const T& operator*() const& noexcept { return value(); }
  T* operator->() noexcept { return std::get_if<0>(&state_); }
  const T* operator->() const noexcept { return std::get_if<0>(&state_); }

  /// Only valid when !has_value().
  const Error& error() const& noexcept { return *std::get_if<1>(&state_); }
  TransportError code() const noexcept {
    return has_value() ? TransportError::ok : std::get_if<1>(&state_)->code;
  }

 private:
  std::variant<T, Error> state_;
};

/// Result of an operation that produces no value.
struct Status {
  Error error;
  bool ok() const noexcept { return error.code == TransportError::ok; }
  explicit operator bool() const noexcept { return ok(); }
  TransportError code() const noexcept { return error.code; }
  std::string message() const { return error.message(); }
  static Status success() noexcept { return {}; }
};

inline Status make_status(TransportError code, std::string detail = {}) {
  return Status{Error{code, std::move(detail)}};
}

}  // namespace tofpipe::transport
