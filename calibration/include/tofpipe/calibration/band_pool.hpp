// A fixed set of worker threads that run one function over the row bands of a frame: band 0 on
// the calling thread, bands 1..N−1 on the workers (created once, at setup). run() is noexcept and
// allocation-free (binary semaphores hand the work over and back), so the calibration node can
// spread its per-pixel work over 2 cores for latency. Work that writes only its own band's pixels
// gives the same bits for any number of bands.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <semaphore>
#include <thread>
#include <vector>

namespace tofpipe::calibration {

class BandPool {
 public:
  using Task = void (*)(void* context, std::uint32_t band, std::uint32_t bands) noexcept;

  /// bands ≥ 1: starts bands − 1 worker threads (setup time; throws std::system_error).
  explicit BandPool(std::uint32_t bands);
  ~BandPool();
  BandPool(const BandPool&) = delete;
  BandPool& operator=(const BandPool&) = delete;

  /// task(context, b, bands) for every band b, concurrently; returns when all are done.
  void run(Task task, void* context) noexcept;
  std::uint32_t bands() const noexcept { return std::uint32_t(workers_.size()) + 1; }

  /// Rows [first, last) of band b of `rows` rows split into `bands` (as equal as integers allow).
  static std::uint32_t band_begin(std::uint32_t rows, std::uint32_t band,
                                  std::uint32_t bands) noexcept {
    return std::uint32_t(std::uint64_t(rows) * band / bands);
  }

 private:
  struct Worker {
    std::binary_semaphore start{0}, done{0};
    std::thread thread;
  };
  void work(std::uint32_t band) noexcept;

  std::vector<std::unique_ptr<Worker>> workers_;
  std::atomic<bool> stop_{false};
  Task task_ = nullptr;
  void* context_ = nullptr;
};

}  // namespace tofpipe::calibration
