#include "runtime/periodic_task.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <stdexcept>

namespace diffctl {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

timespec ToTimespec(std::int64_t ns) {
  return {static_cast<time_t>(ns / kNsPerS), static_cast<long>(ns % kNsPerS)};
}

// Creates a thread with SCHED_FIFO at `priority` (and no pinning) that
// returns at once: whether the process may.
bool CanCreateFifo(int priority) {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
  pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
  sched_param param{};
  param.sched_priority = priority;
  pthread_attr_setschedparam(&attr, &param);
  pthread_t t;
  const int rc = pthread_create(&t, &attr, [](void*) -> void* { return nullptr; }, nullptr);
  pthread_attr_destroy(&attr);
  if (rc != 0) return false;
  pthread_join(t, nullptr);
  return true;
}

// Touches a stack area so that its pages are resident before the loop.
[[gnu::noinline]] void PrefaultStack() {
  constexpr std::size_t kBytes = 128 * 1024;
  volatile unsigned char area[kBytes];
  for (std::size_t i = 0; i < kBytes; i += 4096) area[i] = 0;
  [[maybe_unused]] const unsigned char touched = area[0];
}

}  // namespace

std::int64_t MonotonicClock::NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

void MonotonicClock::SleepUntilNs(std::int64_t t_ns) {
  const timespec ts = ToTimespec(t_ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// ------------------------------------------------------------- schedule ----

PeriodicSchedule::PeriodicSchedule(std::int64_t period_ns, std::int64_t start_ns, int halt_after)
    : period_(period_ns), start_(start_ns), next_(start_ns), halt_after_(halt_after) {
  if (period_ns <= 0) throw std::invalid_argument("PeriodicSchedule: period must be > 0");
}

void PeriodicSchedule::OnWake(std::int64_t now_ns) {
  wake_ = now_ns;
  stats_.wake_latency.Add(now_ns - next_);
  if (last_wake_ >= 0) stats_.period_error.Add((now_ns - last_wake_) - period_ * (k_ - last_k_));
  last_wake_ = now_ns;
  last_k_ = k_;
  ++stats_.activations;
}

bool PeriodicSchedule::OnDone(std::int64_t now_ns) {
  stats_.execution.Add(now_ns - wake_);
  const std::int64_t following = next_ + period_;
  if (now_ns > following) {
    // Overrun: the activation due at `following` (and maybe more) was
    // missed. Go on at the first grid point still ahead, on the same grid.
    ++stats_.overruns;
    ++consecutive_;
    if (consecutive_ > stats_.max_consecutive_overruns) stats_.max_consecutive_overruns = consecutive_;
    const std::int64_t k_ahead = (now_ns - start_) / period_ + 1;
    stats_.skipped += k_ahead - (k_ + 1);
    k_ = k_ahead;
  } else {
    consecutive_ = 0;
    ++k_;
  }
  next_ = start_ + k_ * period_;
  if (halt_after_ > 0 && consecutive_ >= halt_after_ && !halted_) {
    halted_ = true;
    return true;
  }
  return false;
}

// ------------------------------------------------------------ privilege ----

RealtimeCapability ProbeRealtime() {
  RealtimeCapability c;
  const int top = sched_get_priority_max(SCHED_FIFO);
  if (CanCreateFifo(top)) {
    c.fifo = true;
    c.max_priority = top;
  } else {
    rlimit rl{};
    if (getrlimit(RLIMIT_RTPRIO, &rl) == 0 && rl.rlim_cur > 0) {
      const int limit = static_cast<int>(std::min<rlim_t>(rl.rlim_cur, static_cast<rlim_t>(top)));
      if (CanCreateFifo(limit)) {
        c.fifo = true;
        c.max_priority = limit;
      }
    }
  }
  rlimit ml{};
  c.lock_memory = geteuid() == 0 || (getrlimit(RLIMIT_MEMLOCK, &ml) == 0 && ml.rlim_cur == RLIM_INFINITY);
  utsname u{};
  if (uname(&u) == 0) {
    c.kernel = std::string(u.release) + " " + u.version;
    c.preempt_rt = std::strstr(u.version, "PREEMPT_RT") != nullptr;
  }
  std::ifstream rt("/sys/kernel/realtime");
  int flag = 0;
  if (rt >> flag && flag == 1) c.preempt_rt = true;
  return c;
}

std::string RealtimeFixHint() {
  return "to allow it, run as root, or give the binary the capabilities "
         "(sudo setcap cap_sys_nice,cap_ipc_lock+ep build/bin/diffctl), or add to "
         "/etc/security/limits.conf the lines '<user> - rtprio 99' and '<user> - memlock "
         "unlimited' and log in again";
}

TaskPlan PlanTask(const TaskRequest& r, const RealtimeCapability& c) {
  if (r.policy == SchedulingPolicy::kOther) return {SchedulingPolicy::kOther, 0, ""};
  if (!c.fifo) {
    return {SchedulingPolicy::kOther, 0,
            "SCHED_FIFO is not permitted: the " + r.name +
                " task runs with SCHED_OTHER, its timing is not guaranteed; " + RealtimeFixHint()};
  }
  if (r.priority > c.max_priority) {
    return {SchedulingPolicy::kFifo, c.max_priority,
            "the " + r.name + " task's priority " + std::to_string(r.priority) +
                " is above the allowed " + std::to_string(c.max_priority) +
                " (RLIMIT_RTPRIO): it runs at " + std::to_string(c.max_priority)};
  }
  return {SchedulingPolicy::kFifo, r.priority, ""};
}

std::string LockMemory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return "";
  return std::string("mlockall failed (") + std::strerror(errno) +
         "): pages may be swapped or faulted in during the loop; " + RealtimeFixHint();
}

// ----------------------------------------------------------------- task ----

PeriodicTask::PeriodicTask(const TaskRequest& request, const TaskPlan& plan, Clock* clock,
                           std::function<void()> body, std::function<void()> on_halt)
    : request_(request), plan_(plan), clock_(clock), body_(std::move(body)), on_halt_(std::move(on_halt)) {
  if (!(request.period_s > 0.0)) throw std::invalid_argument("PeriodicTask: period must be > 0");
}

PeriodicTask::~PeriodicTask() { Stop(); }

void PeriodicTask::Start(std::int64_t start_ns) {
  if (started_) return;
  const auto period = static_cast<std::int64_t>(std::llround(request_.period_s * 1e9));
  if (start_ns < 0) {
    const std::int64_t now = clock_->NowNs();
    start_ns = (now / period + 1) * period;  // the next whole period
  }
  schedule_ = std::make_unique<PeriodicSchedule>(period, start_ns, request_.halt_after_overruns);
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  if (plan_.policy == SchedulingPolicy::kFifo) {
    pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
    sched_param param{};
    param.sched_priority = plan_.priority;
    pthread_attr_setschedparam(&attr, &param);
  }
  if (request_.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(request_.cpu, &set);
    pthread_attr_setaffinity_np(&attr, sizeof set, &set);
  }
  auto trampoline = [](void* self) -> void* {
    static_cast<PeriodicTask*>(self)->Loop();
    return nullptr;
  };
  int rc = pthread_create(&thread_, &attr, trampoline, this);
  pthread_attr_destroy(&attr);
  realtime_ = rc == 0 && plan_.policy == SchedulingPolicy::kFifo;
  if (rc != 0) {  // refused (EPERM, EINVAL on a bad CPU): plain attributes
    rc = pthread_create(&thread_, nullptr, trampoline, this);
    if (rc != 0) throw std::runtime_error("cannot start the " + request_.name + " task: " + std::strerror(rc));
  }
  started_ = true;
}

void PeriodicTask::Stop() {
  if (!started_) return;
  stop_.store(true, std::memory_order_release);
  pthread_join(thread_, nullptr);
  started_ = false;
}

void PeriodicTask::Loop() {
  PrefaultStack();
  PeriodicSchedule& s = *schedule_;
  while (!stop_.load(std::memory_order_acquire)) {
    clock_->SleepUntilNs(s.next_ns());
    if (stop_.load(std::memory_order_acquire)) break;
    s.OnWake(clock_->NowNs());
    body_();
    if (s.OnDone(clock_->NowNs()) && on_halt_) on_halt_();
  }
}

}  // namespace diffctl
