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
};

// A server's command with its place in the server's sequence.
struct PortCommand {
  Command command;  // points: a view into the slot seq % kPortSlots
  std::int64_t seq = 0;
  std::int64_t arrival_ns = 0;
};

// Everything the tasks share, allocated once before they start.
struct Shared {
  SpscRing<Command, 64> commands;             // script → control
  SpscRing<SupervisorDecision, 16> decisions; // supervisor → control
  TripleBuffer<SupervisorInput> snapshot;     // control → supervisor
  TripleBuffer<NodeStatus> status;            // control → main thread
  SpscRing<LogRow, 2048> log;                 // control → log task
  std::atomic<bool> halt_requested{false};    // overrun policy → control
  std::atomic<bool> halted_by_overruns{false};
  std::atomic<std::int64_t> log_dropped{0};
  std::atomic<std::int64_t> commands_sent{0};
  // The port (server → control): commands, their point slots, the halt.
  SpscRing<PortCommand, kPortSlots> port_commands;
  std::array<std::array<Waypoint, NodePort::kMaxPoints>, kPortSlots> port_points{};
  std::atomic<std::int64_t> port_released{0};  // commands (by seq) the control task is done with
  std::atomic<std::int64_t> halt_seq{-1};      // a halt after this many server commands; −1: none
  std::atomic<std::int64_t> halt_arrival_ns{0};
  TripleBuffer<LiveStatus> live;               // control → server
  Histogram command_latency{0, 10'000, 20'000};
  std::array<const TaskStats*, kNodeTasks.size()> stats{};
};

class Port final : public NodePort {
 public:
  Port(Shared* shared, const Scenario* scenario) : shared_(shared), scenario_(scenario) {}
  std::span<const TimedCommand> ScriptCommands() const override { return scenario_->commands; }
  const Params& params() const override { return scenario_->params; }
  bool Submit(const Command& command, std::span<const Waypoint> points,
              std::int64_t arrival_ns) override {
    if (points.size() > static_cast<std::size_t>(kMaxPoints)) return false;
    if (pushed_ - shared_->port_released.load(std::memory_order_acquire) >=
        static_cast<std::int64_t>(kPortSlots)) {
      return false;  // every slot is still in use
    }
    auto& slot = shared_->port_points[static_cast<std::size_t>(pushed_) % kPortSlots];
    std::copy(points.begin(), points.end(), slot.begin());
    PortCommand pc{command, pushed_, arrival_ns};
    pc.command.points = {slot.data(), points.size()};
    if (!shared_->port_commands.TryPush(pc)) return false;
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
    case NodeTask::kCommand:
      return "command";
    case NodeTask::kTelemetry:
      return "telemetry";
  }
  return "?";
}

NodeSummary RunRealtimeNode(const Scenario& scenario, double duration_s, CycleSink* log,
                            const std::atomic<bool>& stop,
                            const std::function<void(const NodeStatus&)>& status,
                            const NodeHooks* hooks) {
  const Params& p = scenario.params;
  NodeSummary summary;
  summary.capability = ProbeRealtime();
  auto note = [&](const std::string& m) {
    if (!m.empty() && std::find(summary.messages.begin(), summary.messages.end(), m) ==
                          summary.messages.end()) {
      summary.messages.push_back(m);
    }
  };
  if (p.runtime.lock_memory) note(LockMemory());
  if (scenario.plant.model == PlantModel::kKinematic) {
    note("plant.model: kinematic is simulated in lockstep only (diffctl sim): the real-time "
         "robot is the dynamic plant, driven by the duties");
  }

  // The tasks: what each asks for, and what it gets here.
  auto request = [&](const char* name, double period_s, int priority) {
    TaskRequest r;
    r.name = name;
    r.period_s = period_s;
    r.priority = priority;
    r.policy = p.runtime.policy;
    return r;
  };
  const auto& prio = p.runtime.priorities;  // control, supervisor, vision, command, telemetry
  TaskRequest control_req = request("control", p.controller.period_s, prio[0]);
  control_req.cpu = p.runtime.cpu_affinity;
  control_req.halt_after_overruns =
      p.runtime.overrun_policy == OverrunPolicy::kHalt ? p.runtime.overrun_halt_after : 0;
  // The simulated world runs above the controller: the robot's physics are on time.
  const TaskRequest physics_req =
      request("physics", 1.0 / p.runtime.physics_rate_hz, std::min(prio[0] + 5, 99));
  const TaskRequest supervisor_req = request("supervisor", p.supervisor.period_s, prio[1]);
  const TaskRequest vision_req =
      request("vision", 1.0 / std::max(100.0, 2.0 * scenario.vision.rate_hz), prio[2]);
  const TaskRequest script_req = request("command", 0.02, prio[3]);
  const TaskRequest log_req = request("telemetry", 0.05, prio[4]);
  auto plan = [&](const TaskRequest& r) {
    TaskPlan pl = PlanTask(r, summary.capability);
    if (!pl.message.empty()) {
      // One line for all tasks when none may use SCHED_FIFO.
      note(summary.capability.fifo ? pl.message
                                   : "SCHED_FIFO is not permitted: the tasks run with SCHED_OTHER, "
                                     "their timing is not guaranteed; " + RealtimeFixHint());
    }
    return pl;
  };

  auto shared = std::make_unique<Shared>();
  MonotonicClock clock;
  SimRobot robot(scenario, &clock);
  ControlCycle cycle(p, GainContextOf(scenario));
  cycle.Start(scenario.plant.initial_pose, robot.Read());
  Supervisor supervisor(p.supervisor);
  constexpr std::int64_t kGrid = kNs / 10;  // tasks start on the next 0.1 s after a 0.1 s margin
  const std::int64_t t0 = (clock.NowNs() / kGrid + 2) * kGrid;
  auto since_start = [&](std::int64_t now_ns) { return static_cast<double>(now_ns - t0) * 1e-9; };

  // Control: docs/architecture.md §2 steps 1–9 on fixed buffers.
  std::array<PoseFix, kMaxFixesPerCycle> fixes{};
  std::array<Command, kMaxCommandsPerCycle> commands{};
  std::array<std::int64_t, kMaxCommandsPerCycle> arrivals{};  // 0: a script's command
  SupervisorDecision decision;
  std::int64_t cycles = 0;
  std::int64_t port_consumed = 0, discard_below = 0, from_port = 0, discarded = 0;
  std::int64_t last_script = -1, last_port = -1;
  bool last_from_port = false;
  auto control_body = [&] {
    const double t = since_start(clock.NowNs());
    CycleInput in;
    in.t_s = t;
    in.encoders = robot.Read();
    std::size_t nf = 0;
    while (nf < fixes.size() && robot.Poll(t, &fixes[nf])) ++nf;
    // The server's halt first: every command it queued before the halt is
    // dropped, those after it are applied after it.
    const std::int64_t halt_seq = shared->halt_seq.exchange(-1, std::memory_order_acq_rel);
    const bool port_halt = halt_seq >= 0;
    if (port_halt) discard_below = std::max(discard_below, halt_seq);
    std::size_t nc = 0;
    while (nc < commands.size() && shared->commands.TryPop(&commands[nc])) {
      arrivals[nc++] = 0;
      ++last_script;  // the script's commands arrive in order
      last_from_port = false;
    }
    PortCommand pc;
    while (nc < commands.size() && shared->port_commands.TryPop(&pc)) {
      ++port_consumed;
      if (pc.seq < discard_below) {
        ++discarded;
        continue;
      }
      ++from_port;
      last_port = pc.seq;
      last_from_port = true;
      arrivals[nc] = pc.arrival_ns;
      commands[nc++] = pc.command;
    }
    bool have_decision = false;
    while (shared->decisions.TryPop(&decision)) have_decision = true;
    in.fixes = {fixes.data(), nf};
    in.commands = {commands.data(), nc};
    in.supervisor = have_decision ? &decision : nullptr;
    const bool overrun_halt = shared->halt_requested.exchange(false, std::memory_order_acq_rel);
    in.halt = port_halt || overrun_halt;
    in.halt_reason = overrun_halt ? HaltReason::kOverruns : HaltReason::kCommand;
    const CycleRecord& r = cycle.Step(in);
    robot.Write(r.duty_pct);
    // The planner has copied the points: the slots are free again.
    shared->port_released.store(port_consumed, std::memory_order_release);
    const std::int64_t written_ns = clock.NowNs();
    for (std::size_t k = 0; k < nc; ++k) {
      if (arrivals[k] > 0) shared->command_latency.Add(written_ns - arrivals[k]);
    }
    if (port_halt) {
      shared->command_latency.Add(written_ns -
                                  shared->halt_arrival_ns.load(std::memory_order_relaxed));
    }
    shared->snapshot.Write(cycle.supervisor_input());
    const PlantSnapshot& world = robot.Latest();
    if (!shared->log.TryPush({r, world.pose})) {
      shared->log_dropped.fetch_add(1, std::memory_order_relaxed);
    }
    ++cycles;
    NodeStatus& st = shared->status.back();
    st.t_s = t;
    st.estimate = r.estimate;
    st.truth = world.pose;
    st.mode = r.mode;
    st.theta = r.theta;
    st.cycles = cycles;
    st.halt_reason = r.halt_reason;
    shared->status.Publish();
    LiveStatus& live = shared->live.back();
    live.t_s = t;
    live.estimate = r.estimate;
    live.covariance = r.covariance;
    live.truth = world.pose;
    live.has_truth = true;
    live.mode = r.mode;
    live.halt_reason = r.halt_reason;
    live.target = cycle.planner().target();
    live.ref = r.reference.pose;
    live.error = r.error;
    live.vision = r.fixes_fused > 0;
    {
      const std::span<const Pose2> vp = cycle.planner().virtual_points();
      live.num_virtual_points = static_cast<int>(std::min(vp.size(), live.virtual_points.size()));
      std::copy_n(vp.begin(), live.num_virtual_points, live.virtual_points.begin());
      live.virtual_points_version = cycle.planner().virtual_points_version();
    }
    live.command_id = cycle.planner().target().command_id;
    live.last_script_command = last_script;
    live.last_port_command = last_port;
    live.last_from_port = last_from_port;
    live.reference = r.reference.twist;
    live.desired = r.desired;
    live.measured = r.measured;
    live.duty_pct = r.duty_pct;
    live.theta = r.theta;
    live.cycles = cycles;
    live.commands_accepted = cycle.counters().commands_accepted;
    live.commands_rejected = cycle.counters().commands_rejected;
    live.commands_discarded = discarded;
    live.watchdog_stops = cycle.counters().watchdog_stops;
    live.last_rejection = cycle.last_rejection();
    live.published_ns = clock.NowNs();
    shared->live.Publish();
    if (hooks != nullptr && hooks->after_cycle) hooks->after_cycle(cycles);
  };
  auto on_overruns = [&] {
    shared->halted_by_overruns.store(true, std::memory_order_relaxed);
    shared->halt_requested.store(true, std::memory_order_release);
  };

  // Supervisor: arrival, retries and aborts, every supervisor.period.
  auto supervisor_body = [&] {
    const SupervisorInput& in = shared->snapshot.Read();
    const SupervisorDecision d = supervisor.Step(in);
    if (d.arrived || d.abort || d.retry) shared->decisions.TryPush(d);
  };

  // Script: the scenario's commands at their times.
  std::size_t next_command = 0;
  auto script_body = [&] {
    const double t = since_start(clock.NowNs());
    while (next_command < scenario.commands.size() && scenario.commands[next_command].t_s <= t) {
      if (!shared->commands.TryPush(scenario.commands[next_command].command)) break;  // next time
      ++next_command;
      shared->commands_sent.fetch_add(1, std::memory_order_relaxed);
    }
  };

  // Log: whatever the control task left, written at the lowest priority.
  std::int64_t log_rows = 0;
  auto log_body = [&] {
    LogRow row;
    while (shared->log.TryPop(&row)) {
      if (log != nullptr) log->OnCycle(row.record, row.truth, NAN);
      ++log_rows;
    }
  };

  robot.Start(physics_req, plan(physics_req), vision_req, plan(vision_req), t0);
  const TaskPlan control_plan = plan(control_req);
  PeriodicTask control(control_req, control_plan, &clock, control_body, on_overruns);
  PeriodicTask supervisor_task(supervisor_req, plan(supervisor_req), &clock, supervisor_body);
  PeriodicTask script(script_req, plan(script_req), &clock, script_body);
  PeriodicTask log_task(log_req, plan(log_req), &clock, log_body);
  control.Start(t0);
  supervisor_task.Start(t0);
  script.Start(t0);
  log_task.Start(t0);
  shared->stats = {&control.stats(),      &supervisor_task.stats(), &robot.physics_stats(),
                   &robot.vision_stats(), &script.stats(),          &log_task.stats()};
  Port port(shared.get(), &scenario);
  if (hooks != nullptr && hooks->on_started) hooks->on_started(port);

  // The calling thread: waits, reports, stops.
  const auto wall_start = std::chrono::steady_clock::now();
  std::int64_t next_status = t0 + kNs;
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::int64_t now = clock.NowNs();
    if (stop.load() || (duration_s > 0.0 && since_start(now) >= duration_s)) break;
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
  supervisor_task.Stop();
  robot.Stop();
  log_task.Stop();
  log_body();  // what is left in the ring, now that the control task is stopped
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  summary.cycles = cycles;
  summary.log_rows = log_rows;
  summary.log_dropped = shared->log_dropped.load();
  summary.commands_sent = shared->commands_sent.load();
  summary.commands_accepted = cycle.counters().commands_accepted;
  summary.commands_rejected = cycle.counters().commands_rejected;
  summary.frames_lost = robot.frames_lost();
  summary.commands_from_port = from_port;
  summary.commands_discarded = discarded;
  summary.watchdog_stops = cycle.counters().watchdog_stops;
  summary.command_latency = shared->command_latency;
  summary.events_applied = static_cast<std::int64_t>(robot.events_applied());
  summary.halted_by_overruns = shared->halted_by_overruns.load();
  summary.control = control.stats();
  summary.supervisor = supervisor_task.stats();
  summary.physics = robot.physics_stats();
  summary.vision = robot.vision_stats();
  summary.script = script.stats();
  summary.log = log_task.stats();
  summary.realtime = control.realtime();
  summary.final_mode = std::string(MotionModeName(cycle.planner().mode()));
  summary.final_estimate = cycle.record().estimate;
  summary.final_truth = robot.Latest().pose;
  return summary;
}

}  // namespace diffctl
