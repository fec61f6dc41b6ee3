// A one-line progress indicator on stderr for the CLI's long runs: the
// simulated time of `diffctl sim`, the runs of `sim --seeds` and of
// `tune --search`.
#pragma once

#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace diffctl {

enum class ProgressMode {
  kOff,   // never
  kAuto,  // only when the stream is a terminal, and only once the work has run 0.3 s
  kOn,    // always, from the first update; plain lines when the stream is not a terminal
};

enum class ProgressUnit {
  kSimSeconds,  // simulated time: done/total s, percent, realtime factor, ETA
  kRuns,        // whole runs: done/total runs, percent, ETA
};

/// The text after the bar, e.g. "12.3/20.0 s   61 %  9464x real time  ETA 0.2 s"
/// or, once done >= total, "20/20 runs  100 %  in 3.1 s". `elapsed_s` is the
/// wall time so far, `rate` the units done per wall second (the realtime
/// factor of simulated seconds; 0: done / elapsed_s; NaN: not known, neither
/// the factor nor the ETA is shown).
std::string ProgressText(double done, double total, ProgressUnit unit, double elapsed_s,
                         double rate = 0.0);

/// On a terminal one line, redrawn in place at most 10 times a second and
/// finished (left at 100 % with a newline) by Finish(); otherwise (kOn only)
/// plain lines, at most one a second, and the final one. Update and Finish
/// may be called from any thread.
class ProgressBar {
 public:
  explicit ProgressBar(ProgressMode mode, ProgressUnit unit, std::FILE* out = stderr);
  /// Ends a line left open (an exception before Finish) with a newline.
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Whether anything may be drawn (the mode, and for kAuto a terminal).
  bool enabled() const { return enabled_; }

  void Update(double done, double total);
  /// The final state (done = the last total) when anything was shown (or
  /// with kOn); afterwards Update draws nothing.
  void Finish();

 private:
  using Clock = std::chrono::steady_clock;
  void Draw(double done, double total, Clock::time_point now);  // with mutex_ held

  std::FILE* out_;
  ProgressUnit unit_;
  bool enabled_ = false;  // mode and stream allow drawing
  bool forced_ = false;   // kOn: no start delay
  bool tty_ = false;
  int columns_ = 80;
  int bar_width_ = -1;  // chosen at the first line
  Clock::time_point start_;
  Clock::time_point last_draw_{};
  bool have_first_ = false;  // the first update, from which kSimSeconds measures its rate
  Clock::time_point first_time_{};
  double first_done_ = 0.0;
  std::mutex mutex_;
  bool shown_ = false;      // something was written
  bool line_open_ = false;  // a terminal line without its newline yet
  bool finished_ = false;
  bool final_drawn_ = false;
  double total_ = 0.0;
};

}  // namespace diffctl
