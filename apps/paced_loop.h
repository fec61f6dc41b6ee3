// What the tools with a paced real-time loop share (`diffctl board-emu`,
// `diffctl camera`): the monotonic clock, absolute-time sleeps, and Ctrl-C /
// SIGTERM ending the loop.
#pragma once

#include <atomic>
#include <csignal>
#include <cstdint>
#include <ctime>

namespace diffctl {

/// CLOCK_MONOTONIC [ns].
inline std::int64_t NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

/// Sleeps until the absolute CLOCK_MONOTONIC time `t_ns` (EINTR: returns; the loop looks again).
inline void SleepUntil(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

/// Set by SIGINT or SIGTERM while a StopOnSignals lives.
inline std::atomic<bool> g_loop_stop{false};
extern "C" inline void OnLoopStopSignal(int) { g_loop_stop.store(true); }

/// Ctrl-C and SIGTERM set g_loop_stop, for as long as it lives.
struct StopOnSignals {
  StopOnSignals() {
    g_loop_stop.store(false);
    std::signal(SIGINT, OnLoopStopSignal);
    std::signal(SIGTERM, OnLoopStopSignal);
  }
  ~StopOnSignals() {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  }
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;
};

}  // namespace diffctl
