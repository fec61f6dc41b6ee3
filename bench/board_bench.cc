// The motor board link's cost on the control task: BoardDrive::Read (the
// newest STATE from the link thread's triple buffer) plus BoardDrive::Write
// (a DUTY encoded into the link thread's mailbox), over a real
// pseudo-terminal with io/board_emulator.h answering on its other side, as
// `diffctl run --board` sees `diffctl board-emu`. Target: median ≤ 2 µs
// (docs/bench.md). The calls are paced 1 ms apart (a 1 kHz control task),
// so that the link thread writes each DUTY as in a run; the reported time is
// that of the calls alone (manual timing), with median and p99 as counters,
// and the link thread's delay from Write to write(2) beside them.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <stdlib.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "config/scenario.h"
#include "io/board_drive.h"
#include "io/board_emulator.h"
#include "tests/io/pty_board.h"

namespace diffctl {
namespace {

std::int64_t Now() { return test::MonotonicNs(); }

void BM_BoardDriveReadWrite(benchmark::State& state) {
  // As the control task runs: SCHED_FIFO above the link thread, so that
  // waking it does not switch to it (unprivileged: the timings include that).
  sched_param sp{};
  sp.sched_priority = 80;
  const bool fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
  test::PtyBoard board;
  BoardDriveOptions o;
  o.board.port = board.path();
  o.control_period_s = 0.001;  // a 1 kHz control task, the fastest diffctl runs
  BoardDrive drive(o);
  drive.Activate(Now());
  std::vector<double> samples_ns;
  samples_ns.reserve(1 << 20);
  double duty = 0.0;
  for (auto _ : state) {
    const std::int64_t t0 = Now();
    const EncoderReading r = drive.Read();
    drive.Write({duty, -duty});
    const std::int64_t t1 = Now();
    benchmark::DoNotOptimize(r);
    duty = duty > 10.0 ? 0.0 : duty + 0.01;
    const double ns = static_cast<double>(t1 - t0);
    state.SetIterationTime(ns * 1e-9);
    if (samples_ns.size() < samples_ns.capacity()) samples_ns.push_back(ns);
    const std::int64_t until = t0 + 1'000'000;
    while (Now() < until) std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  drive.Deactivate();
  if (!samples_ns.empty()) {
    std::sort(samples_ns.begin(), samples_ns.end());
    state.counters["median_us"] = samples_ns[samples_ns.size() / 2] * 1e-3;
    state.counters["p99_us"] = samples_ns[samples_ns.size() * 99 / 100] * 1e-3;
    state.counters["duty_dropped"] = static_cast<double>(drive.duty_dropped());
    state.counters["write_delay_p50_us"] = drive.write_delay().Percentile(0.5) * 1e-3;
    state.counters["write_delay_p99_us"] = drive.write_delay().Percentile(0.99) * 1e-3;
  }
  state.counters["sched_fifo"] = fifo ? 1 : 0;
  sp.sched_priority = 0;
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
}
// 10 000 calls, 10 s (a minimum time would count the manual time of the calls alone).
BENCHMARK(BM_BoardDriveReadWrite)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(10000);

}  // namespace
}  // namespace diffctl
