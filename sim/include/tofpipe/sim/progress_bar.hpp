// A progress bar on a terminal stream for long pre-renders (the sim node, `tofpipe sim render`):
//   render mirror_wall  [##############..................]  45%  3.1 s
// usable directly as a ProgressCallback (renderer.hpp). On a terminal it redraws one line at most
// 10 times a second; on a pipe or file (a launcher's log) it prints a line at each quarter, so
// logs stay short. Thread-compatible, not thread-safe (the renderer reports from one thread).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>

namespace tofpipe::sim {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label, std::FILE* stream = stderr)
      : label_(std::move(label)),
        stream_(stream),
        terminal_(::isatty(::fileno(stream)) == 1),
        start_(std::chrono::steady_clock::now()) {}

  /// done of total work units; draws when due. total 0 is ignored.
  void operator()(std::uint64_t done, std::uint64_t total) {
    if (total == 0 || finished_) return;
    if (done > total) done = total;
    const auto now = std::chrono::steady_clock::now();
    const int percent = static_cast<int>(100 * done / total);
    if (terminal_) {
      if (done != total && now - last_draw_ < std::chrono::milliseconds(100)) return;
      draw(percent, now, '\r');
      last_draw_ = now;
    } else {
      const int quarter = percent / 25;
      if (quarter <= last_quarter_) return;
      last_quarter_ = quarter;
      draw(percent, now, '\0');
      std::fputc('\n', stream_);
    }
    if (done == total) finish();
  }

  /// Ends the line (a terminal bar) once; called by a 100 % report or by the owner.
  void finish() {
    if (finished_) return;
    finished_ = true;
    if (terminal_) std::fputc('\n', stream_);
    std::fflush(stream_);
  }

  double elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  void draw(int percent, std::chrono::steady_clock::time_point now, char lead) {
    constexpr int kWidth = 32;
    const int filled = percent * kWidth / 100;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(kWidth - filled), '.');
    const double seconds = std::chrono::duration<double>(now - start_).count();
    if (lead != '\0') std::fputc(lead, stream_);
    std::fprintf(stream_, "%s  [%s] %3d%%  %.1f s", label_.c_str(), bar.c_str(), percent, seconds);
    std::fflush(stream_);
  }

  std::string label_;
  std::FILE* stream_;
  bool terminal_;
  bool finished_ = false;
  int last_quarter_ = -1;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace tofpipe::sim
