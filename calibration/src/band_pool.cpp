#include "tofpipe/calibration/band_pool.hpp"

namespace tofpipe::calibration {

BandPool::BandPool(std::uint32_t bands) {
  // Every Worker exists before the first thread reads workers_.
  for (std::uint32_t b = 1; b < bands; ++b) workers_.push_back(std::make_unique<Worker>());
  for (std::uint32_t b = 1; b < bands; ++b)
    workers_[b - 1]->thread = std::thread([this, b] { work(b); });
}

BandPool::~BandPool() {
  stop_.store(true, std::memory_order_relaxed);
  for (auto& w : workers_) w->start.release();  // the release orders stop_ before the wake-up
  for (auto& w : workers_) w->thread.join();
}

void BandPool::work(std::uint32_t band) noexcept {
  Worker& w = *workers_[band - 1];
  for (;;) {
    w.start.acquire();
    if (stop_.load(std::memory_order_relaxed)) return;
    task_(context_, band, bands());
    w.done.release();
  }
}

void BandPool::run(Task task, void* context) noexcept {
  task_ = task;  // published to the workers by start.release()
  context_ = context;
  for (auto& w : workers_) w->start.release();
  task(context, 0, bands());
  for (auto& w : workers_) w->done.acquire();
}

}  // namespace tofpipe::calibration
