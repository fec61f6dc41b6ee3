#include "runtime/realtime_node.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <span>
#include <thread>

#include "core/supervisor.h"
#include "runtime/sim_robot.h"
#include "runtime/spsc_ring.h"
#include "runtime/triple_buffer.h"

namespace diffctl {
namespace {

constexpr std::int64_t kNs = 1'000'000'000;
constexpr int kMaxFixesPerCycle = 64;
constexpr int kMaxCommandsPerCycle = 16;
constexpr std::size_t kPortSlots = 32;  // commands a server may have queued at once

struct LogRow {
  CycleRecord record;
  Pose2 truth;
  bool has_link = false;
  LinkHealth link;
};

// A server's command with its place in the server's sequence.
struct PortCommand {
  Command command;  // points: a view into its prepared slot (core/prepared.h)
  std::int64_t seq = 0;
  std::int64_t arrival_ns = 0;
};

// Everything the tasks share, allocated once before they start.
struct Shared {
  Shared(const Params& params, bool script_has_paths, bool script_has_trajectories)
      : port_plans(params, params.planner.path_slots),
        script_plans(params, script_has_paths ? params.planner.path_slots : 1),
        port_trajectories(params, params.planner.path_slots),
        script_trajectories(params, script_has_trajectories ? params.planner.path_slots : 1) {}
  SpscRing<Command, 64> commands;             // script → control
  SpscRing<SupervisorDecision, 16> decisions; // supervisor → control
  TripleBuffer<SupervisorInput> snapshot;     // control → supervisor
  TripleBuffer<NodeStatus> status;            // control → main thread
  SpscRing<LogRow, 2048> log;                 // control → log task
  std::atomic<bool> halt_requested{false};    // overrun policy → control
  std::atomic<bool> halted_by_overruns{false};
  std::atomic<std::int64_t> log_dropped{0};
  std::atomic<std::int64_t> commands_sent{0};
  // The port (server → control): commands and the halt.
  SpscRing<PortCommand, kPortSlots> port_commands;
  std::atomic<std::int64_t> halt_seq{-1};      // a halt after this many server commands; −1: none
  std::atomic<std::int64_t> halt_arrival_ns{0};
  TripleBuffer<LiveStatus> live;               // control → server
  Histogram command_latency{0, 10'000, 20'000};
  Histogram fix_delay{0, 100'000, 5'000};  // a fix's arrival → the cycle that fuses it, 0..500 ms
  std::array<const TaskStats*, kNodeTasks.size()> stats{};
  // follow_path plans (validated, fitted, profiled) and set_trajectory point
  // lists (validated, copied), prepared by their producer (the server's
  // thread, the script task) and swapped in by the control task.
  PathPlanPool port_plans;
  PathPlanPool script_plans;
  TrajectoryPool port_trajectories;
  TrajectoryPool script_trajectories;
};

// A follow_path or set_trajectory made ready on the producer's side
// (core/prepared.h): the command to queue, its slot set; nullptr with `note`
// saying why when no slot is free or the command is refused.
template <class Slot>
const Command* Prepare(SlotPool<Slot>* pool, const Command& command, SubmitNote* note) {
  Slot* slot = pool->Acquire();
  if (slot == nullptr) {
    if (note != nullptr) {
      note->error.Set("busy: %d %s commands are queued or running (planner.path_slots); "
                      "send it again",
                      pool->size(), CommandName(command.type).data());
    }
    return nullptr;
  }
  Message why;
  if (!slot->Prepare(command, &why)) {
    slot->Release();
    if (note != nullptr) note->error = why;
    return nullptr;
  }
  if (note != nullptr) note->warning = slot->warning();
  return &slot->command();
}

class Port final : public NodePort {
 public:
  Port(Shared* shared, const Scenario* scenario) : shared_(shared), scenario_(scenario) {}
  std::span<const TimedCommand> ScriptCommands() const override { return scenario_->commands; }
  const Params& params() const override { return scenario_->params; }
  bool Submit(const Command& command, std::span<const Waypoint> points, std::int64_t arrival_ns,
              SubmitNote* note) override {
    PortCommand pc{command, pushed_, arrival_ns};
    pc.command.points = points;
    pc.command.plan = nullptr;
    pc.command.trajectory = nullptr;
    // A follow_path is validated, fitted and profiled, a set_trajectory
    // validated and copied, here on the server's thread: the control task
    // only swaps them in.
    const Command* prepared = &pc.command;
    if (command.type == CommandType::kFollowPath) {
      prepared = Prepare(&shared_->port_plans, pc.command, note);
    } else if (command.type == CommandType::kSetTrajectory) {
      prepared = Prepare(&shared_->port_trajectories, pc.command, note);
    } else {
      pc.command.points = {};  // no other command has points
    }
    if (prepared == nullptr) return false;
    pc.command = *prepared;
    if (!shared_->port_commands.TryPush(pc)) {
      ReleasePrepared(pc.command);
      if (note != nullptr) note->error.Set("busy: the control task's command mailbox is full; send it again");
      return false;
    }
    ++pushed_;
    return true;
  }
  void Halt(std::int64_t arrival_ns) override {
    shared_->halt_arrival_ns.store(arrival_ns, std::memory_order_relaxed);
    shared_->halt_seq.store(pushed_, std::memory_order_release);
  }
  const LiveStatus& ReadStatus() override { return shared_->live.Read(); }
  const TaskStats& Stats(NodeTask task) const override {
    return *shared_->stats[static_cast<std::size_t>(task)];
  }
  const Histogram& CommandLatency() const override { return shared_->command_latency; }

 private:
  Shared* shared_;
  const Scenario* scenario_;
  std::int64_t pushed_ = 0;  // the server thread's
};

// The control task's body (docs/architecture.md): each period it reads the
// drive and the pose source, takes the halt, the script's and the server's
// commands and the supervisor's decision, steps the control cycle, writes
// the duties, and publishes what it did to the supervisor, the log, the main
// thread and the server. Fixed buffers only: it never allocates, locks or blocks.
class ControlTask {
 public:
  ControlTask(const Scenario& scenario, const NodeParts& parts, Shared* shared, Clock* clock,
              std::int64_t t0_ns, const NodeHooks* hooks)
      : parts_(parts),
        shared_(shared),
        clock_(clock),
        t0_ns_(t0_ns),
        hooks_(hooks),
        period_ns_(std::max<std::int64_t>(1, std::llround(scenario.params.controller.period_s * 1e9))),
        cycle_(scenario.params, GainContextOf(scenario)) {
    cycle_.Start(scenario.plant.initial_pose, parts_.drive.Read());
  }

  void Run() {
    const std::int64_t now_ns = clock_->NowNs();
    const double t = SinceStart(now_ns);
    CycleInput in;
    // The cycle's time is its activation's on the task's grid t0 + k·T, not
    // the moment it woke: the discrete law, the reference model and the
    // planner's ghost all step by T, and a late wake-up must not make the
    // reference jump. The counts keep their own time (the filter predicts
    // to it): carrying the pose on to the grid time at a measured or
    // commanded twist was tried and tracked worse on the emulated board.
    in.t_s = GridSinceStart(now_ns);
    in.encoders = parts_.drive.Read();
    in.fixes = TakeFixes(t, in.encoders.t_s);
    const std::int64_t halt_seq = TakeCommands();
    const bool port_halt = halt_seq >= 0;
    in.commands = {commands_.data(), num_commands_};
    bool have_decision = false;
    while (shared_->decisions.TryPop(&decision_)) have_decision = true;
    in.supervisor = have_decision ? &decision_ : nullptr;
    const bool overrun_halt = shared_->halt_requested.exchange(false, std::memory_order_acq_rel);
    const bool link_lost = parts_.drive.Lost(t);
    in.halt = port_halt || overrun_halt || link_lost;
    in.halt_reason = link_lost      ? HaltReason::kLinkLost
                     : overrun_halt ? HaltReason::kOverruns
                                    : HaltReason::kCommand;

    const CycleRecord& r = cycle_.Step(in);
    parts_.drive.Write(r.duty_pct);
    RecordLatency(port_halt);
    ++cycles_;
    Publish(r, t);
    if (hooks_ != nullptr && hooks_->after_cycle) hooks_->after_cycle(cycles_);
  }

  const ControlCycle& cycle() const { return cycle_; }
  std::int64_t cycles() const { return cycles_; }
  std::int64_t from_port() const { return from_port_; }
  std::int64_t discarded() const { return discarded_; }
  std::int64_t held() const { return held_count_; }
  double SinceStart(std::int64_t now_ns) const { return static_cast<double>(now_ns - t0_ns_) * 1e-9; }

  // The fixes delivered by `now_s`, the ones held back last cycle first. A
  // fix captured after the encoders' time (a motor board's counts are up to
  // a stream period old; a pose stream on loopback is quicker) waits for the
  // next cycle: the filter cannot fuse a fix beyond its newest prediction.
  std::span<const PoseFix> TakeFixes(double now_s, double encoders_t_s) {
    std::size_t nf = 0, held = 0;
    auto place = [&](const PoseFix& f) {
      if (f.t_s > encoders_t_s && held < held_.size() && f.t_s < encoders_t_s + kMaxHold_s) {
        next_held_[held++] = f;
        ++held_count_;
      } else {
        fixes_[nf++] = f;  // (beyond the hold: the filter counts it from the future)
        // (The fixes that came before the first cycle waited for the start,
        // not for a cycle: they are not counted.)
        if (std::isfinite(f.arrival_s) && f.arrival_s >= 0.0) {
          shared_->fix_delay.Add(std::llround((now_s - f.arrival_s) * 1e9));
        }
      }
    };
    for (std::size_t k = 0; k < num_held_ && nf < fixes_.size(); ++k) place(held_[k]);
    PoseFix f;
    while (nf < fixes_.size() && parts_.poses.Poll(now_s, &f)) place(f);
    std::copy_n(next_held_.begin(), held, held_.begin());
    num_held_ = held;
    return {fixes_.data(), nf};
  }
  /// The latest activation of the control grid at or before `now_ns`, since the start [s].
  double GridSinceStart(std::int64_t now_ns) const {
    const std::int64_t since = std::max<std::int64_t>(0, now_ns - t0_ns_);
    return static_cast<double>(since / period_ns_ * period_ns_) * 1e-9;
  }

 private:
  // The server's halt first: every command it queued before the halt is
  // dropped (its plan released), those after it are applied after it. Then
  // up to kMaxCommandsPerCycle commands, the script's first. Returns the
  // halt's sequence number, −1 without one.
  std::int64_t TakeCommands() {
    const std::int64_t halt_seq = shared_->halt_seq.exchange(-1, std::memory_order_acq_rel);
    if (halt_seq >= 0) discard_below_ = std::max(discard_below_, halt_seq);
    std::size_t nc = 0;
    while (nc < commands_.size() && shared_->commands.TryPop(&commands_[nc])) {
      arrivals_[nc++] = 0;
      ++last_script_;  // the script's commands arrive in order
      last_from_port_ = false;
    }
    PortCommand pc;
    while (nc < commands_.size() && shared_->port_commands.TryPop(&pc)) {
      if (pc.seq < discard_below_) {
        ReleasePrepared(pc.command);
        ++discarded_;
        continue;
      }
      ++from_port_;
      last_port_ = pc.seq;
      last_from_port_ = true;
      arrivals_[nc] = pc.arrival_ns;
      commands_[nc++] = pc.command;
    }
    num_commands_ = nc;
    return halt_seq;
  }

  // From each command's arrival to the duty written.
  void RecordLatency(bool port_halt) {
    const std::int64_t written_ns = clock_->NowNs();
    for (std::size_t k = 0; k < num_commands_; ++k) {
      if (arrivals_[k] > 0) shared_->command_latency.Add(written_ns - arrivals_[k]);
    }
    if (port_halt) {
      shared_->command_latency.Add(written_ns -
                                   shared_->halt_arrival_ns.load(std::memory_order_relaxed));
    }
  }

  // The supervisor's snapshot, the log row, the main thread's status and the server's.
  void Publish(const CycleRecord& r, double t) {
    shared_->snapshot.Write(cycle_.supervisor_input());
    Pose2 truth{NAN, NAN, NAN};
    const bool has_truth = parts_.sim != nullptr;
    if (has_truth) truth = parts_.sim->Latest().pose;
    const bool has_link = parts_.drive.ReadLink(t, &link_);
    if (!shared_->log.TryPush({r, truth, has_link, link_})) {
      shared_->log_dropped.fetch_add(1, std::memory_order_relaxed);
    }
    const bool has_poses = parts_.poses.ReadHealth(&poses_);
    if (has_poses) {
      const EkfCounters& ekf = cycle_.ekf().counters();
      poses_.gated = ekf.rejected;
      poses_.too_old = ekf.too_old;
      poses_.from_future = ekf.from_future;
      poses_.held = held_count_;
    }
    NodeStatus& st = shared_->status.back();
    st.t_s = t;
    st.estimate = r.estimate;
    st.truth = truth;
    st.mode = r.mode;
    st.theta = r.theta;
    st.cycles = cycles_;
    st.halt_reason = r.halt_reason;
    st.has_link = has_link;
    st.link = link_;
    st.has_poses = has_poses;
    if (has_poses) st.poses = poses_;
    shared_->status.Publish();
    LiveStatus& live = shared_->live.back();
    live.t_s = t;
    live.estimate = r.estimate;
    live.covariance = r.covariance;
    live.truth = truth;
    live.has_truth = has_truth;
    live.mode = r.mode;
    live.halt_reason = r.halt_reason;
    live.target = cycle_.planner().target();
    live.ref = r.reference.pose;
    live.error = r.error;
    live.vision = r.fixes_fused > 0;
    const std::span<const Pose2> vp = cycle_.planner().virtual_points();
    live.num_virtual_points = static_cast<int>(std::min(vp.size(), live.virtual_points.size()));
    std::copy_n(vp.begin(), live.num_virtual_points, live.virtual_points.begin());
    live.virtual_points_version = cycle_.planner().virtual_points_version();
    live.command_id = cycle_.planner().target().command_id;
    live.last_script_command = last_script_;
    live.last_port_command = last_port_;
    live.last_from_port = last_from_port_;
    live.has_link = has_link;
    live.link = link_;
    live.has_poses = has_poses;
    if (has_poses) live.poses = poses_;
    live.reference = r.reference.twist;
    live.desired = r.desired;
    live.measured = r.measured;
    live.duty_pct = r.duty_pct;
    live.theta = r.theta;
    live.cycles = cycles_;
    live.commands_accepted = cycle_.counters().commands_accepted;
    live.commands_rejected = cycle_.counters().commands_rejected;
    live.commands_discarded = discarded_;
    live.watchdog_stops = cycle_.counters().watchdog_stops;
    live.last_rejection = cycle_.last_rejection();
    live.published_ns = clock_->NowNs();
    shared_->live.Publish();
  }

  NodeParts parts_;
  Shared* shared_;
  Clock* clock_;
  std::int64_t t0_ns_;
  const NodeHooks* hooks_;
  std::int64_t period_ns_;  // the control grid's T, as the periodic task rounds it
  ControlCycle cycle_;
  std::array<PoseFix, kMaxFixesPerCycle> fixes_{};
  static constexpr double kMaxHold_s = 0.1;
  std::array<PoseFix, 16> held_{}, next_held_{};  // captured after the encoders' time
  std::size_t num_held_ = 0;
  std::int64_t held_count_ = 0;
  PoseSourceHealth poses_{};
  std::array<Command, kMaxCommandsPerCycle> commands_{};
  std::array<std::int64_t, kMaxCommandsPerCycle> arrivals_{};  // 0: a script's command
  std::size_t num_commands_ = 0;
  SupervisorDecision decision_;
  LinkHealth link_;
  std::int64_t cycles_ = 0;
  std::int64_t discard_below_ = 0, from_port_ = 0, discarded_ = 0;
  std::int64_t last_script_ = -1, last_port_ = -1;
  bool last_from_port_ = false;
};

// The script task: the scenario's commands at their times; a follow_path or
// set_trajectory is made ready here before it is queued.
class ScriptTask {
 public:
  ScriptTask(const Scenario& scenario, Shared* shared) : scenario_(scenario), shared_(shared) {}
  void Run(double t) {
    while (next_ < scenario_.commands.size() && scenario_.commands[next_].t_s <= t) {
      Command c = scenario_.commands[next_].command;
      bool ready = true;
      if (c.type == CommandType::kFollowPath) {
        ready = PrepareInSlot(&shared_->script_plans, &c);
      } else if (c.type == CommandType::kSetTrajectory) {
        ready = PrepareInSlot(&shared_->script_trajectories, &c);
      }
      if (!ready) break;  // every slot is queued or driven: next time
      if (!shared_->commands.TryPush(c)) {
        ReleasePrepared(c);
        break;  // next time
      }
      ++next_;
      shared_->commands_sent.fetch_add(1, std::memory_order_relaxed);
    }
  }

 private:
  const Scenario& scenario_;
  Shared* shared_;
  std::size_t next_ = 0;
};

}  // namespace

const char* NodeTaskName(NodeTask task) {
  switch (task) {
    case NodeTask::kControl:
      return "control";
    case NodeTask::kSupervisor:
      return "supervisor";
    case NodeTask::kPhysics:
      return "physics";
    case NodeTask::kVision:
      return "vision";
    case NodeTask::kScript:
      return "script";
    case NodeTask::kLog:
      return "log";
  }
  return "?";
}

namespace {

// What each task asks for (runtime.priorities, periods), and the notes of
// what it gets here (once each).
struct TaskSetup {
  TaskSetup(const Scenario& scenario, NodeSummary* summary) : summary_(summary) {
    const Params& p = scenario.params;
    auto request = [&](const char* name, double period_s, int priority) {
      TaskRequest r;
      r.name = name;
      r.period_s = period_s;
      r.priority = priority;
      r.policy = p.runtime.policy;
      return r;
    };
    const auto& prio = p.runtime.priorities;  // control, supervisor, vision, script, log
    control = request("control", p.controller.period_s, prio[0]);
    control.cpu = p.runtime.cpu_affinity;
    control.halt_after_overruns =
        p.runtime.overrun_policy == OverrunPolicy::kHalt ? p.runtime.overrun_halt_after : 0;
    // The simulated world runs above the controller: the robot's physics are on time.
    physics = request("physics", 1.0 / p.runtime.physics_rate_hz, std::min(prio[0] + 5, 99));
    supervisor = request("supervisor", p.supervisor.period_s, prio[1]);
    vision = request("vision", 1.0 / std::max(100.0, 2.0 * scenario.vision.rate_hz), prio[2]);
    script = request("script", 0.02, prio[3]);
    log = request("log", 0.05, prio[4]);
  }
  TaskPlan Plan(const TaskRequest& r) {
    TaskPlan pl = PlanTask(r, summary_->capability);
    if (!pl.message.empty()) {
      // One line for all tasks when none may use SCHED_FIFO.
      Note(summary_->capability.fifo ? pl.message
                                     : "SCHED_FIFO is not permitted: the tasks run with SCHED_OTHER, "
                                       "their timing is not guaranteed; " + RealtimeFixHint());
    }
    return pl;
  }
  void Note(const std::string& m) {
    auto& ms = summary_->messages;
    if (!m.empty() && std::find(ms.begin(), ms.end(), m) == ms.end()) ms.push_back(m);
  }
  TaskRequest control, physics, supervisor, vision, script, log;

 private:
  NodeSummary* summary_;
};

}  // namespace

NodeSummary RunRealtimeNode(const Scenario& scenario, const NodeParts& parts, double duration_s,
                            CycleSink* log, const std::atomic<bool>& stop,
                            const std::function<void(const NodeStatus&)>& status,
                            const NodeHooks* hooks) {
  const Params& p = scenario.params;
  NodeSummary summary;
  summary.capability = ProbeRealtime();
  TaskSetup tasks(scenario, &summary);
  if (p.runtime.lock_memory) tasks.Note(LockMemory());
  if (parts.sim != nullptr && scenario.plant.model == PlantModel::kKinematic) {
    tasks.Note("plant.model: kinematic is simulated in lockstep only (diffctl sim): the real-time "
               "robot is the dynamic plant, driven by the duties");
  }

  auto shared = std::make_unique<Shared>(p, HasCommand(scenario, CommandType::kFollowPath),
                                         HasCommand(scenario, CommandType::kSetTrajectory));
  MonotonicClock clock;
  constexpr std::int64_t kGrid = kNs / 10;  // tasks start on the next 0.1 s after a 0.1 s margin
  const std::int64_t t0 = (clock.NowNs() / kGrid + 2) * kGrid;
  parts.drive.Activate(t0);
  try {
    parts.poses.Activate(t0);
  } catch (...) {
    parts.drive.Deactivate();  // a board is stopped and released whatever fails after it
    throw;
  }
  ControlTask control_task(scenario, parts, shared.get(), &clock, t0, hooks);
  Supervisor supervisor(p.supervisor);
  ScriptTask script_task(scenario, shared.get());

  auto on_overruns = [&] {
    shared->halted_by_overruns.store(true, std::memory_order_relaxed);
    shared->halt_requested.store(true, std::memory_order_release);
  };
  // Supervisor: arrival, retries and aborts, every supervisor.period.
  auto supervisor_body = [&] {
    const SupervisorDecision d = supervisor.Step(shared->snapshot.Read());
    if (d.arrived || d.abort || d.retry) shared->decisions.TryPush(d);
  };
  // Log: whatever the control task left, written at the lowest priority.
  std::int64_t log_rows = 0;
  auto log_body = [&] {
    LogRow row;
    while (shared->log.TryPop(&row)) {
      if (log != nullptr) log->OnCycle(row.record, row.truth, NAN, row.has_link ? &row.link : nullptr);
      ++log_rows;
    }
  };

  if (parts.sim != nullptr) {
    parts.sim->Start(tasks.physics, tasks.Plan(tasks.physics), tasks.vision,
                     tasks.Plan(tasks.vision), t0);
  }
  PeriodicTask control(tasks.control, tasks.Plan(tasks.control), &clock,
                       [&] { control_task.Run(); }, on_overruns);
  PeriodicTask supervisor_task(tasks.supervisor, tasks.Plan(tasks.supervisor), &clock,
                               supervisor_body);
  PeriodicTask script(tasks.script, tasks.Plan(tasks.script), &clock,
                      [&] { script_task.Run(control_task.SinceStart(clock.NowNs())); });
  PeriodicTask log_task(tasks.log, tasks.Plan(tasks.log), &clock, log_body);
  control.Start(t0);
  supervisor_task.Start(t0);
  script.Start(t0);
  log_task.Start(t0);
  static const TaskStats kNotRun{};
  shared->stats = {&control.stats(),
                   &supervisor_task.stats(),
                   parts.sim != nullptr ? &parts.sim->physics_stats() : &kNotRun,
                   parts.sim != nullptr ? &parts.sim->vision_stats() : &kNotRun,
                   &script.stats(),
                   &log_task.stats()};
  Port port(shared.get(), &scenario);
  if (hooks != nullptr && hooks->on_started) hooks->on_started(port);

  // The calling thread: waits, reports, stops.
  const auto wall_start = std::chrono::steady_clock::now();
  std::int64_t next_status = t0 + kNs;
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::int64_t now = clock.NowNs();
    if (stop.load() || (duration_s > 0.0 && control_task.SinceStart(now) >= duration_s)) break;
    if (status && now >= next_status) {
      NodeStatus st = shared->status.Read();
      st.overruns = control.stats().overruns;
      status(st);
      next_status += kNs;
    }
  }
  if (hooks != nullptr && hooks->on_stopping) hooks->on_stopping();
  script.Stop();
  control.Stop();
  parts.drive.Deactivate();
  parts.poses.Deactivate();
  supervisor_task.Stop();
  if (parts.sim != nullptr) parts.sim->Stop();
  log_task.Stop();
  log_body();  // what is left in the ring, now that the control task is stopped
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  const ControlCycle& cycle = control_task.cycle();
  summary.t0_ns = t0;
  summary.has_poses = parts.poses.ReadHealth(&summary.poses);
  if (summary.has_poses) {
    summary.poses.gated = cycle.ekf().counters().rejected;
    summary.poses.too_old = cycle.ekf().counters().too_old;
    summary.poses.from_future = cycle.ekf().counters().from_future;
    summary.poses.held = control_task.held();
  }
  summary.cycles = control_task.cycles();
  summary.log_rows = log_rows;
  summary.log_dropped = shared->log_dropped.load();
  summary.commands_sent = shared->commands_sent.load();
  summary.commands_accepted = cycle.counters().commands_accepted;
  summary.commands_rejected = cycle.counters().commands_rejected;
  summary.commands_from_port = control_task.from_port();
  summary.commands_discarded = control_task.discarded();
  summary.watchdog_stops = cycle.counters().watchdog_stops;
  summary.command_latency = shared->command_latency;
  summary.fix_delay = shared->fix_delay;
  summary.halted_by_overruns = shared->halted_by_overruns.load();
  summary.control = control.stats();
  summary.supervisor = supervisor_task.stats();
  summary.script = script.stats();
  summary.log = log_task.stats();
  summary.realtime = control.realtime();
  summary.final_mode = std::string(MotionModeName(cycle.planner().mode()));
  summary.final_estimate = cycle.record().estimate;
  summary.final_truth = {NAN, NAN, NAN};
  if (parts.sim != nullptr) {
    summary.frames_lost = parts.sim->frames_lost();
    summary.events_applied = static_cast<std::int64_t>(parts.sim->events_applied());
    summary.physics = parts.sim->physics_stats();
    summary.vision = parts.sim->vision_stats();
    summary.final_truth = parts.sim->Latest().pose;
  }
  return summary;
}

NodeSummary RunRealtimeNode(const Scenario& scenario, double duration_s, CycleSink* log,
                            const std::atomic<bool>& stop,
                            const std::function<void(const NodeStatus&)>& status,
                            const NodeHooks* hooks) {
  MonotonicClock clock;
  SimRobot robot(scenario, &clock);
  return RunRealtimeNode(scenario, NodeParts{robot, robot, &robot}, duration_s, log, stop, status,
                         hooks);
}

}  // namespace diffctl
