// Worker threads that fill frames for the sim node in parallel: worker w owns its own Simulator
// and fills the frames w, w + N, w + 2N, ... (N workers) into messages the main thread loaned.
// The main thread publishes in index order, so frames leave in sequence and the output is the
// same as one Simulator's (a frame is a pure function of seed, plan and index). With N = 2 on
// two cores a frame may take up to 2 frame periods to fill, which is what lets the corner scene
// (≈ 40 ms per frame on one core) run at 30 fps.
//
// Priority: the workers may run at a lower priority (SCHED_IDLE, or a nice value; both per thread
// on Linux): the sim stands in for a camera, which costs the host no CPU, so its rendering should
// yield the cores to calibration and range instead of delaying their frames (p99 latency). A nice
// worker still takes its weighted share of a contended core (nice 10: weight 110 against 1024, ≈ 10
// %); a SCHED_IDLE one has weight 3 (≈ 0.3 %), i.e. it runs on otherwise idle cores, and with N
// workers each has N frame periods per frame. Frames are stamped at publish by the main thread,
// which keeps its priority, so the render time is not latency.
//
// Protocol (all under one mutex): the main thread assign()s a job to an idle worker, later
// wait()s for it to be done, reads/publishes the messages, and assigns the next job. A worker
// touches its Simulator only inside a job, so the main thread may call that Simulator (set_plan,
// stamp) whenever the worker is idle or done.
#pragma once

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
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
  /// `nice` (0..19) is added to each worker thread's priority; 0 leaves it as it is.
  /// `idle_scheduling`: the workers run under SCHED_IDLE (then `nice` is moot).
  explicit FrameWorkers(std::size_t count, int nice = 0, bool idle_scheduling = false)
      : slots_(count), nice_(nice), idle_scheduling_(idle_scheduling) {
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

  /// True once a worker asked for SCHED_IDLE and the kernel refused (it then runs at `nice`).
  /// Known only after the workers started, e.g. after the first wait().
  bool idle_scheduling_refused() const noexcept {
    return idle_refused_.load(std::memory_order_relaxed);
  }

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
    // Linux: a nice value belongs to the thread (its tid), not to the process. Lowering one's
    // own priority needs no privilege; should it fail anyway, the worker just runs at normal
    // priority (the frames are the same).
    if (nice_ != 0) (void)setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), nice_);
    if (idle_scheduling_) {
      const sched_param param{};  // SCHED_IDLE takes priority 0
      if (pthread_setschedparam(pthread_self(), SCHED_IDLE, &param) != 0)
        idle_refused_.store(true, std::memory_order_relaxed);  // runs at `nice` instead
    }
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
  int nice_ = 0;
  bool idle_scheduling_ = false;
  std::atomic<bool> idle_refused_{false};
};

}  // namespace tofpipe::nodes
