// Worker threads that fill frames for the sim node in parallel: worker w owns its own Simulator
// and fills the frames w, w + N, w + 2N, ... (N workers) into messages the main thread loaned.
// The main thread publishes in index order, so frames leave in sequence and the output is the
// same as one Simulator's (a frame is a pure function of seed, plan and index). With N = 2 on
// two cores a frame may take up to 2 frame periods to fill, which is what lets the corner scene
// (≈ 40 ms per frame on one core) run at 30 fps.
//
// Protocol (all under one mutex): the main thread assign()s a job to an idle worker, later
// wait()s for it to be done, reads/publishes the messages, and assigns the next job. A worker
// touches its Simulator only inside a job, so the main thread may call that Simulator (set_plan,
// stamp) whenever the worker is idle or done.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace tofpipe::nodes {

class FrameWorkers {
 public:
  explicit FrameWorkers(std::size_t count) : slots_(count) {
    for (std::size_t w = 0; w < count; ++w) {
      threads_.emplace_back([this, w] { loop(w); });
    }
  }
  ~FrameWorkers() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }
  FrameWorkers(const FrameWorkers&) = delete;
  FrameWorkers& operator=(const FrameWorkers&) = delete;

  std::size_t size() const noexcept { return slots_.size(); }

  /// Gives worker `w` (idle or done) a job.
  void assign(std::size_t w, std::function<void()> job) {
    {
      std::lock_guard lock(mutex_);
      slots_[w].job = std::move(job);
      slots_[w].state = State::assigned;
    }
    wake_.notify_all();
  }

  /// Waits until worker `w`'s job is done; false if it has none. `error` gets what the job
  /// threw ("" if nothing).
  bool wait(std::size_t w, std::string& error) {
    std::unique_lock lock(mutex_);
    if (slots_[w].state == State::idle) return false;
    done_.wait(lock, [&] { return slots_[w].state == State::done; });
    slots_[w].state = State::idle;
    error = std::move(slots_[w].error);
    slots_[w].error.clear();
    return true;
  }

 private:
  enum class State { idle, assigned, running, done };
  struct Slot {
    State state = State::idle;
    std::function<void()> job;
    std::string error;
  };

  void loop(std::size_t w) {
    while (true) {
      std::function<void()> job;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || slots_[w].state == State::assigned; });
        if (stop_) return;
        slots_[w].state = State::running;
        job = std::move(slots_[w].job);
      }
      std::string error;
      try {
        job();
      } catch (const std::exception& e) {
        error = e.what();
      }
      {
        std::lock_guard lock(mutex_);
        slots_[w].error = std::move(error);
        slots_[w].state = State::done;
      }
      done_.notify_all();
    }
  }

  std::vector<Slot> slots_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  bool stop_ = false;
};

}  // namespace tofpipe::nodes
