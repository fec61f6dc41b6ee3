#include "apps/progress.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace diffctl {
namespace {

constexpr double kStartDelayS = 0.3;    // kAuto: nothing for shorter work
constexpr double kTtyIntervalS = 0.1;   // a terminal line: at most 10 redraws a second
constexpr double kLineIntervalS = 1.0;  // plain lines: at most one a second
constexpr int kMaxBarWidth = 30;
constexpr int kMinBarWidth = 8;

std::string Duration(double s) {
  if (!std::isfinite(s) || s < 0.0) return "?";
  if (s < 10.0) return fmt::format("{:.1f} s", s);
  if (s < 60.0) return fmt::format("{:.0f} s", s);
  const auto whole = static_cast<long long>(std::llround(s));
  if (whole < 3600) return fmt::format("{}:{:02}", whole / 60, whole % 60);
  return fmt::format("{}:{:02}:{:02}", whole / 3600, whole / 60 % 60, whole % 60);
}

// Whole percent, 100 only when done.
int Percent(double done, double total) {
  if (!(total > 0.0) || done >= total) return 100;
  return std::clamp(static_cast<int>(std::floor(100.0 * done / total)), 0, 99);
}

}  // namespace

std::string ProgressText(double done, double total, ProgressUnit unit, double elapsed_s,
                         double rate) {
  const bool complete = !(total > 0.0) || done >= total;
  if (rate == 0.0 && done > 0.0 && elapsed_s > 0.0) rate = done / elapsed_s;
  std::string text;
  if (unit == ProgressUnit::kSimSeconds) {
    const int digits = total < 10.0 ? 2 : 1;
    text =
        fmt::format("{:.{}f}/{:.{}f} s  {:3} %", done, digits, total, digits, Percent(done, total));
    if (rate > 0.0 && std::isfinite(rate)) text += fmt::format("  {:.0f}x real time", rate);
  } else {
    text = fmt::format("{:.0f}/{:.0f} runs  {:3} %", done, total, Percent(done, total));
  }
  if (complete) {
    text += "  in " + Duration(elapsed_s);
  } else if (rate > 0.0) {
    text += "  ETA " + Duration((total - done) / rate);
  }
  return text;
}

ProgressBar::ProgressBar(ProgressMode mode, ProgressUnit unit, std::FILE* out)
    : out_(out), unit_(unit), start_(Clock::now()) {
  const int fd = fileno(out_);
  tty_ = fd >= 0 && isatty(fd) == 1;
  forced_ = mode == ProgressMode::kOn;
  enabled_ = forced_ || (mode == ProgressMode::kAuto && tty_);
  if (tty_) {
    winsize w{};
    if (ioctl(fd, TIOCGWINSZ, &w) == 0 && w.ws_col > 0) columns_ = w.ws_col;
  }
}

ProgressBar::~ProgressBar() {
  std::lock_guard lock(mutex_);
  if (line_open_) {
    std::fputc('\n', out_);
    std::fflush(out_);
  }
}

void ProgressBar::Update(double done, double total) {
  if (!enabled_) return;
  const Clock::time_point now = Clock::now();
  std::lock_guard lock(mutex_);
  if (finished_) return;
  total_ = total;
  if (!have_first_) {
    have_first_ = true;
    first_time_ = now;
    first_done_ = done;
  }
  const double since_start = std::chrono::duration<double>(now - start_).count();
  if (!forced_ && since_start < kStartDelayS) return;
  const double since_draw = std::chrono::duration<double>(now - last_draw_).count();
  if (shown_ && since_draw < (tty_ ? kTtyIntervalS : kLineIntervalS)) return;
  Draw(done, total, now);
}

void ProgressBar::Finish() {
  if (!enabled_) return;
  const Clock::time_point now = Clock::now();
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (!shown_ && !forced_) return;  // kAuto and the work was short: nothing at all
  if (!final_drawn_) Draw(total_, total_, now);
  if (line_open_) {
    std::fputc('\n', out_);
    line_open_ = false;
  }
  std::fflush(out_);
}

void ProgressBar::Draw(double done, double total, Clock::time_point now) {
  // Simulated time: the rate since the first update, which leaves out the
  // run's set-up (it is the loop's realtime factor); runs: since the start.
  double rate = unit_ == ProgressUnit::kSimSeconds ? NAN : 0.0;  // NaN: not known yet
  const double since_first = std::chrono::duration<double>(now - first_time_).count();
  if (unit_ == ProgressUnit::kSimSeconds && have_first_ && since_first > 0.0 &&
      done > first_done_) {
    rate = (done - first_done_) / since_first;
  }
  const std::string text =
      ProgressText(done, total, unit_, std::chrono::duration<double>(now - start_).count(), rate);
  // "  [###...] text", the bar shrunk (or left out) to keep the line within
  // the terminal's width: a wrapped line cannot be redrawn in place.
  // The width is chosen at the first line with room for its text to grow (a
  // bar that changes length from line to line is hard to read) and only
  // shrinks when a line would not fit.
  const int text_size = static_cast<int>(text.size());
  if (bar_width_ < 0) {
    // A long line of this total: a 5-digit realtime factor, an ETA of minutes.
    const int widest = std::max<int>(
        text_size,
        static_cast<int>(ProgressText(total, 2.0 * total, unit_, 1.0, 99999.0).size()) + 2);
    bar_width_ = tty_ ? std::min(kMaxBarWidth, columns_ - 1 - 5 - widest) : kMaxBarWidth;
  }
  if (tty_) bar_width_ = std::min(bar_width_, columns_ - 1 - 5 - text_size);
  const int width = bar_width_;
  std::string line = "  ";
  if (width >= kMinBarWidth) {
    const double fraction = total > 0.0 ? std::clamp(done / total, 0.0, 1.0) : 1.0;
    const int filled = static_cast<int>(std::floor(fraction * width));
    line += '[';
    line.append(static_cast<size_t>(filled), '#');
    line.append(static_cast<size_t>(width - filled), '.');
    line += "] ";
  }
  line += text;
  if (tty_ && static_cast<int>(line.size()) > columns_ - 1) {
    line.resize(static_cast<size_t>(std::max(columns_ - 1, 0)));  // ASCII: no character is cut
  }
  if (tty_) {
    fmt::print(out_, "\r{}\x1b[K", line);  // erase what a longer earlier line left
    line_open_ = true;
  } else {
    fmt::print(out_, "{}\n", line);
  }
  std::fflush(out_);
  shown_ = true;
  last_draw_ = now;
  final_drawn_ = !(total > 0.0) || done >= total;
}

}  // namespace diffctl
