#!/usr/bin/env python3
"""Runs the chapter's experiments (scenarios/chapter/) and their baselines,
and writes docs/results.md, the page that puts the chapter's reported results
beside what diffctl measures. Never edit docs/results.md by hand: run

    ./dev results                  # builds, then runs this script
    tools/results.py [--bin build/bin/diffctl] [--seeds 10] [--timing-seconds 60]
                     [--docs docs] [--work out/results] [--figures FILE] [--quick]

What it does:
- each experiment: `diffctl sim` with a log and a summary (the scenario's own
  seed), its figures taken from the summary and the log, and a plot page by
  `diffctl report` in DOCS/results/ID.html;
- the baselines: the same scenarios with one thing changed (adaptation off,
  the other planner mode, controller.law: pure_pursuit, the camera off, the
  3-state or the bias filter), each over --seeds consecutive seeds (mean and
  spread from `diffctl sim --seeds`);
- timing: `diffctl run` in real time on scenarios/chapter/timing.yaml for
  --timing-seconds (the only row that depends on the machine and the moment);
- writes the figures also as FIGURES (default out/bench_figures_chapter.json)
  in the form tools/bench_results.py merges: {"figures": {name: {value, unit,
  better}}}.
--quick: 3 seeds and 5 s of timing, for a smoke test (tests/apps/results_test.sh).
--figures-only: skip the pages and docs/results.md (./dev bench uses it).
Exit 1 when a run fails, with the command and its stderr.
"""
import argparse
import csv
import datetime
import json
import math
import os
import platform
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fail(msg):
    sys.exit(f"results.py: {msg}")


class Runner:
    def __init__(self, args):
        self.bin = args.bin
        self.work = args.work
        self.seeds = args.seeds
        os.makedirs(self.work, exist_ok=True)

    def call(self, argv):
        try:
            p = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True)
        except OSError as e:
            fail(f"{' '.join(argv)} failed to start: {e}")
        if p.returncode != 0:
            fail(f"{' '.join(argv)} failed ({p.returncode}):\n{p.stderr}")
        return p

    def sim(self, run_id, scenario, sets=(), log=True):
        """One run: (summary, rows of the log or None)."""
        summary = os.path.join(self.work, run_id + ".json")
        argv = [self.bin, "sim", scenario, "-q", "--summary", summary]
        for s in sets:
            argv += ["--set", s]
        csv_path = os.path.join(self.work, run_id + ".csv") if log else None
        if log:
            argv += ["--log", csv_path]
        self.call(argv)
        with open(os.path.join(ROOT, summary)) as f:
            result = json.load(f)
        rows = None
        if log:
            with open(os.path.join(ROOT, csv_path)) as f:
                rows = [{k: num(v) for k, v in r.items()} for r in csv.DictReader(f)]
        return result, rows

    def seeds_run(self, run_id, scenario, sets=()):
        summary = os.path.join(self.work, run_id + ".json")
        argv = [self.bin, "sim", scenario, "-q", "--seeds", str(self.seeds), "--summary", summary]
        for s in sets:
            argv += ["--set", s]
        self.call(argv)
        with open(os.path.join(ROOT, summary)) as f:
            return json.load(f)

    def report(self, run_id, out_html, title):
        self.call([self.bin, "report", os.path.join(self.work, run_id + ".csv"), "-o", out_html,
                   "--title", title, "-q"])


def num(v):
    if v == "":
        return math.nan
    try:
        return float(v)
    except ValueError:
        return v


def mm(x, digits=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x * 1000:.{digits}g} mm"


def sig(x, digits=3):
    return f"{x:.{digits}g}"


# --- what each experiment measures, from its summary and log -------------

# The Kalman files' camera (scenarios/chapter/kalman_*.yaml: vision.sigma_xy, sigma_h).
KALMAN_CAMERA_SIGMA_XY, KALMAN_CAMERA_SIGMA_H = 0.005, 0.02


def kalman_cell(s):
    # The camera alone is off by σ√2 in position (RMS of two axes) and σ_h in heading.
    cam_xy, cam_h = KALMAN_CAMERA_SIGMA_XY * math.sqrt(2.0), KALMAN_CAMERA_SIGMA_H
    return (f"estimate RMS {mm(s['ekf_rmse_xy_m'])} and {sig(s['ekf_rmse_h_rad'])} rad against "
            f"the camera's own {mm(cam_xy)} and {sig(cam_h)} rad; NEES {s['ekf_nees_mean']:.2f} "
            f"(3 is consistent); {s['vision_rejected']} fixes rejected")


def halt_distance(rows, t_halt):
    start = next(r for r in rows if r["t"] >= t_halt)
    end = rows[-1]
    return math.hypot(end["x"] - start["x"], end["y"] - start["y"]), start["v"]


def blocked_cell(s, rows):
    pivot = max(abs(r["h"]) for r in rows if 2.0 <= r["t"] <= 3.0)
    late = max((abs(r["cross_track"]) for r in rows
                if 10.0 <= r["t"] < 13.0 and not math.isnan(r["cross_track"])), default=math.nan)
    d, v = halt_distance(rows, 13.0)
    return (f"pivots {pivot:.2f} rad about the held wheel and leaves its line by "
            f"{mm(s['max_cross_track_m'])}; within {mm(late)} of it from 10 s on; blind for 3 s the "
            f"estimate stays within {mm(s['ekf_max_error_blackout_m'])}, the first fix after is "
            f"accepted ({s['vision_rejected']} rejected); halt from {v:.2f} m/s stops in {d * 100:.1f} cm")


def sequence_cell(s, rows):
    turn_v = min(r["v_ref"] for r in rows if 4.3 < r["t"] < 4.9)
    second_v = min(r["v"] for r in rows if 7.8 < r["t"] < 8.6)
    d, v = halt_distance(rows, 12.0)
    return (f"stops to turn 1.3 rad in place (reference speed {turn_v:.2g} m/s); the second command "
            f"at 1.3 rad goes on at ≥ {second_v:.2f} m/s without a stop; final heading "
            f"{s['final_pose'][2]:.3f} rad; max cross-track {mm(s['max_cross_track_m'])}; halt from "
            f"{v:.2f} m/s stops in {d * 100:.1f} cm")


def jumps(rows):
    return sum(1 for a, b in zip(rows, rows[1:]) if b["e_x"] - a["e_x"] > 0.02)


def tuning_cell(s, rows, ghost, calibrated):
    gs, grows = ghost
    return (f"chapter mode: lateral error max {mm(s['max_cross_track_m'])}, RMS "
            f"{mm(s['rms_cross_track_m'])}; x_e saw-tooth of {jumps(rows)} jumps, RMS "
            f"{mm(s['rms_error_x_m'])}. Ghost mode: max {mm(gs['max_cross_track_m'])}, RMS "
            f"{mm(gs['rms_cross_track_m'])}, x_e RMS {mm(gs['rms_error_x_m'])}, {jumps(grows)} jumps. "
            f"With diffctl's calibrated speeds (chapter mode): max "
            f"{mm(calibrated['max_cross_track_m'])}, RMS {mm(calibrated['rms_cross_track_m'])}")


def set_point_cell(cable, free, ghost_cable, ghost_free, integral, ghost_integral):
    return (f"the chapter's law with a 0.02 N cable pull: {mm(cable['final_position_error_m'])} short "
            f"of the target (ghost mode {mm(ghost_cable['final_position_error_m'])}); without the "
            f"cable {mm(free['final_position_error_m'])} (ghost mode "
            f"{mm(ghost_free['final_position_error_m'])}); arrival at {arrival_times(free)}. "
            f"diffctl's hold integral, with the cable: {mm(integral['final_position_error_m'])} "
            f"(ghost mode {mm(ghost_integral['final_position_error_m'])}) after 30 s")


def arrival_times(s):
    return ", ".join(f"{e['t']:.1f} s" for e in s["arrival_events"]) or "none"


def trajectory_cell(s):
    return (f"{s['arrivals']} arrivals (at {arrival_times(s)}), {s['aborts']} aborts; cross-track "
            f"max {mm(s['max_cross_track_m'])}, RMS {mm(s['rms_cross_track_m'])}; final error "
            f"{mm(s['final_position_error_m'])}, {sig(s['final_heading_error_rad'], 2)} rad")


# --- the tables ------------------------------------------------------------

CHAPTER = "scenarios/chapter/"

# (id, title, what the chapter reports)
EXPERIMENTS = [
    ("kalman_1", "Kalman filter simulation 1 (§3.1.7.1), heading 0",
     "plots of the filtered pose against the truth (no figure of merit cited)"),
    ("kalman_2", "Kalman filter simulation 2 (§3.1.7.2), heading π",
     "the same at heading π, across the ±π cut (plots)"),
    ("kalman_3", "Kalman filter simulation 3 (§3.1.7.3), heading π/2",
     "the same at heading π/2 (plots)"),
    ("set_point", "setPoint to (0, 0) (§3.2.1)",
     "1–2 cm from the target, blamed on the pull of the power cable"),
    ("set_velocity_blocked_covered",
     "setVelocity 0.3 m/s, left wheel blocked, colour code covered (§3.2.2)",
     "plots of the run with the wheel held and with the code covered: the camera is blind, "
     "the pose comes from odometry alone"),
    ("set_velocity_sequence", "setVelocity sequence: 0, 1.3, 1.3 rad, halt (§3.2.3)",
     "plots: the robot takes each new direction; halt stops it"),
    ("tuning_very_soft", "Tuning, very soft: K_x 0.1, K_y 20, K_h 2.4 (§5.1.1)",
     "the harder K_y, the smaller the lateral error; x_e a saw-tooth (figures 12–13)"),
    ("tuning_soft", "Tuning, soft: K_y 90 (§5.1.2)",
     "as above"),
    ("tuning_hard", "Tuning, hard: K_y 120 (§5.1.3)", "≤ 2 cm pitch"),
    ("set_trajectory_case_1", "setTrajectory field case 1: a loop back to the start (§5.2)",
     "plots: through each point and back to the start (no figure of merit cited)"),
    ("set_trajectory_case_2", "setTrajectory field case 2: to the far right (§5.2)",
     "plots: through each point (no figure of merit cited)"),
]

# Baselines: (scenario id, [(label, --set list)]); the first is the file as it is.
def figure_key(label):
    """A variant's label as a figure-name part: lower case, [a-z0-9_] only
    ("1.5× mass and inertia, adaptation off" -> "heavy_adaptation_off")."""
    label = label.replace("1.5× mass and inertia", "heavy").replace("planner.mode: ", "planner_")
    return re.sub(r"[^a-z0-9]+", "_", label.lower()).strip("_")


BASELINE_VARIANTS = [
    ("as the file", []),
    ("adaptation off", ["controller.adaptive=false"]),
    ("other planner mode", None),  # filled per scenario: chapter <-> ghost
    ("other speed calibration", None),  # filled per scenario: calibrated_speeds true <-> false
    ("pure_pursuit law", ["controller.law=pure_pursuit"]),
    ("odometry only", ["vision.enabled=false"]),
    ("1.5× mass and inertia", ["plant.mass_scale=1.5", "plant.inertia_scale=1.5"]),
    ("1.5× mass and inertia, adaptation off",
     ["plant.mass_scale=1.5", "plant.inertia_scale=1.5", "controller.adaptive=false"]),
]
# (scenario, its planner mode, whether it measures speeds with the calibration)
BASELINE_SCENARIOS = [
    ("tuning_hard", "chapter", False),
    ("tuning_very_soft", "chapter", False),
    ("set_point", "chapter", True),  # the file: hold_integral 0 (the chapter's law)
    ("set_velocity_blocked_covered", "ghost", True),
    ("set_trajectory_case_1", "ghost", True),
    ("set_trajectory_case_2", "ghost", True),
]
BASELINE_METRICS = [
    ("rms_cross_track_m", "RMS cross-track"),
    ("max_cross_track_m", "max cross-track"),
    ("final_position_error_m", "final error"),
    ("ekf_rmse_xy_m", "estimate RMS"),
]


def spread_cell(stats):
    if not isinstance(stats, dict) or stats.get("mean") is None:
        return "—"
    text = mm(stats["mean"])
    if stats.get("min") is not None and stats["max"] != stats["min"]:
        text += f" ({stats['min'] * 1000:.3g}–{stats['max'] * 1000:.3g})"
    return text


def timing_row(runner, seconds):
    summary = os.path.join(runner.work, "timing.json")
    runner.call([runner.bin, "run", "--script", CHAPTER + "timing.yaml", "--duration", str(seconds),
                 "--no-listen", "--no-http", "-q", "--summary", summary])
    with open(os.path.join(ROOT, summary)) as f:
        s = json.load(f)
    t = s["timing"]
    c, sup = t["control"], t["supervisor"]
    return s, {
        "control_period_mean_ms": 52.0 + c["period_error"]["mean_us"] / 1000,
        "control_period_error_p99_us": c["period_error"]["p99_us"],
        "control_period_error_max_us": max(abs(c["period_error"]["max_us"]), abs(c["period_error"]["min_us"])),
        "control_overruns": c["overruns"],
        "control_activations": c["activations"],
        "control_exec_p99_us": c["execution"]["p99_us"],
        "supervisor_period_mean_ms": 100.0 + sup["period_error"]["mean_us"] / 1000,
        "supervisor_period_error_max_us": max(abs(sup["period_error"]["max_us"]), abs(sup["period_error"]["min_us"])),
        "supervisor_overruns": sup["overruns"],
        "realtime": s.get("realtime"),
        "preempt_rt": s.get("preempt_rt"),
    }


def git(*argv):
    try:
        return subprocess.run(["git", *argv], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    except OSError:
        return ""


DISCUSSION = """\
## Where diffctl departs from the chapter, and why

The chapter's equations have errors that a faithful copy would reproduce;
[math.md](math.md) §8 lists them and diffctl follows [math.md](math.md). The ones that change the
figures above:

- **Units of the gains (erratum 25).** The chapter's K_x, K_y, K_h mixed mm
  and m/s. In SI its very soft, soft and hard controllers are K_y = 20, 90,
  120 1/m² with K_x = 0.1 1/s and K_h = 2.4 1/s ([math.md](math.md) §2); those are the
  values the tuning rows run. diffctl's default is not a fixed K_y but gains
  scheduled with speed from a chosen bandwidth (docs/tuning.md).
- **Signs of the law and its proof (errata 5–9).** K_x x_e enters with a plus
  sign and the Lyapunov function needs the 1/K_y weight; with the chapter's
  signs the along-track error grows. The law is asymptotically stable, not
  "zero in finite time" (erratum 11).
- **The virtual points (erratum 4).** Eq. 8 rotates by θ_v twice and leaves
  out the translation; diffctl rotates by h₀ and adds (x₀, y₀). The chapter's
  planner mode (`planner.mode: chapter`) keeps its jumping points, so its
  saw-tooth x_e appears in the tuning rows; ghost mode tracks a continuously
  moving reference instead and has no saw-tooth.
- **The adaptive law (errata 12–14).** θ₂ and θ₄ take v_m and ω_m as
  regressors, not v̇_d, and the torque map gives M = L(τ_R − τ_L)/(2R).
  Beyond the chapter, [math.md](math.md) §10 adds acceleration feed-forward, midpoint
  damping, normalised and frozen adaptation and a stiffer inner loop.
- **Odometry and the filter (errata 17–23).** 2048 counts a motor turn,
  Δh = (d_R − d_L)/L, and the full EKF update with W Σ Wᵀ and a wrapped
  heading innovation. The default filter also estimates the wheel-radius and
  track errors ([math.md](math.md) §7.1); the Kalman rows run the chapter's 3-state
  filter (`ekf.model: pose`) and the baselines show the bias filter.
- **Arrival and hold ([math.md](math.md) §3).** Halting on arrival overshoots; diffctl
  holds at the target and keeps regulating. In the chapter's planner mode a
  leg has no end, so a robot that misses its target by more than 5 cm would
  drive on for ever; diffctl turns it back (three times) and then halts it.
- **Calibrated speeds (beyond the chapter).** The inner loop measures v and ω
  from the encoders. With the nominal geometry, wheels a little off read a
  turn rate the robot does not have, and the law pays for it with a standing
  lateral error ω_bias/(K_y v_r): that is why the chapter's softer K_y holds
  the line worse, and the tuning rows keep the chapter's nominal geometry to
  show it. diffctl's default (`controller.calibrated_speeds: true`) measures
  them with the bias filter's wheel and track calibration, which removes most
  of it (the tuning cells and the "calibrated speeds" baselines).
- **Integral action in hold (beyond the chapter).** The chapter's law in hold
  answers a steady pull F only with K_x x_e and settles F/((K_v + θ₂) K_x)
  short: the set_point row reproduces the chapter's 1–2 cm that way
  (`controller.hold_integral: 0` in the file). diffctl's default adds
  K_i ∫x_e dt while the robot holds still (K_i = K_x²/2, bounded), which draws
  it back onto the target.
- **What is not the chapter's.** The chapter's robot, cable force and field
  coordinates are not given as numbers: the scenarios state what they assume
  (a 2 % wheel-radius mismatch in the tuning study, a 0.02 N cable, the field
  cases' points). The simulated robot is the model of [math.md](math.md) §4.
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default="build/bin/diffctl")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--timing-seconds", type=float, default=60.0)
    ap.add_argument("--docs", default="docs")
    ap.add_argument("--work", default="out/results")
    ap.add_argument("--figures", default="out/bench_figures_chapter.json")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--figures-only", action="store_true")
    ap.add_argument("--no-timing", action="store_true", help="skip the real-time run")
    args = ap.parse_args()
    if args.quick:
        args.seeds, args.timing_seconds = 3, 5.0
    if args.seeds < 1:
        fail("--seeds must be at least 1")
    if not os.path.isfile(os.path.join(ROOT, args.bin)) and not os.path.isfile(args.bin):
        fail(f"no diffctl at {args.bin}: build first (./dev build)")
    # Before this script rewrites its own pages: did the tree differ from the commit?
    dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    runner = Runner(args)
    pages = os.path.join(args.docs, "results")
    if not args.figures_only:
        os.makedirs(os.path.join(ROOT, pages), exist_ok=True)

    figures = {}

    def figure(name, value, unit, better="lower", target=None):
        if value is not None and not (isinstance(value, float) and math.isnan(value)):
            figures["chapter." + name] = {"value": value, "unit": unit, "better": better,
                                          "group": "chapter"}
            if target is not None:  # what the chapter reports
                figures["chapter." + name]["target"] = target

    # --- experiments ---
    rows_out = []
    for exp_id, title, chapter in EXPERIMENTS:
        scenario = CHAPTER + exp_id + ".yaml"
        s, rows = runner.sim(exp_id, scenario)
        sets_text = ""
        if exp_id.startswith("kalman"):
            cell = kalman_cell(s)
            figure(exp_id + ".ekf_rmse_xy_m", s["ekf_rmse_xy_m"], "m")
            figure(exp_id + ".ekf_nees_mean", s["ekf_nees_mean"], "")
        elif exp_id == "set_point":
            free = runner.sim("set_point_no_cable", scenario, ["events=[]"], log=False)[0]
            gc = runner.sim("set_point_ghost", scenario, ["planner.mode=ghost"], log=False)[0]
            gf = runner.sim("set_point_ghost_no_cable", scenario,
                            ["planner.mode=ghost", "events=[]"], log=False)[0]
            gi = runner.sim("set_point_ghost_integral", scenario,
                            ["planner.mode=ghost", "controller.hold_integral=auto"], log=False)[0]
            ci = runner.sim("set_point_integral", scenario, ["controller.hold_integral=auto"],
                            log=False)[0]
            cell = set_point_cell(s, free, gc, gf, ci, gi)
            sets_text = ("; without the cable add `--set 'events=[]'`; the hold integral: "
                         "`--set controller.hold_integral=auto`")
            figure("set_point.hold_integral_error_m", ci["final_position_error_m"], "m")
            figure("set_point.cable_error_m", s["final_position_error_m"], "m")
            figure("set_point.no_cable_error_m", free["final_position_error_m"], "m")
        elif exp_id == "set_velocity_blocked_covered":
            cell = blocked_cell(s, rows)
            figure(exp_id + ".max_cross_track_m", s["max_cross_track_m"], "m")
            figure(exp_id + ".blackout_error_m", s["ekf_max_error_blackout_m"], "m")
        elif exp_id == "set_velocity_sequence":
            cell = sequence_cell(s, rows)
            figure(exp_id + ".max_cross_track_m", s["max_cross_track_m"], "m")
        elif exp_id.startswith("tuning"):
            ghost = runner.sim(exp_id + "_ghost", scenario, ["planner.mode=ghost"])
            calibrated = runner.sim(exp_id + "_calibrated", scenario,
                                    ["controller.calibrated_speeds=true"], log=False)[0]
            cell = tuning_cell(s, rows, ghost, calibrated)
            sets_text = ("; ghost mode: add `--set planner.mode=ghost`; calibrated speeds: "
                         "`--set controller.calibrated_speeds=true`")
            figure(exp_id + ".calibrated_rms_cross_track_m", calibrated["rms_cross_track_m"], "m")
            figure(exp_id + ".max_cross_track_m", s["max_cross_track_m"], "m",
                   target=0.02 if exp_id == "tuning_hard" else None)  # "≤ 2 cm pitch"
            figure(exp_id + ".rms_cross_track_m", s["rms_cross_track_m"], "m")
            figure(exp_id + ".ghost_rms_cross_track_m", ghost[0]["rms_cross_track_m"], "m")
        else:
            cell = trajectory_cell(s)
            figure(exp_id + ".max_cross_track_m", s["max_cross_track_m"], "m")
            figure(exp_id + ".final_position_error_m", s["final_position_error_m"], "m")
        command = f"`diffctl sim {scenario}`{sets_text}"
        plot = f"[plots](results/{exp_id}.html)"
        if not args.figures_only:
            runner.report(exp_id, os.path.join(pages, exp_id + ".html"), title)
            if exp_id.startswith("tuning"):
                runner.report(exp_id + "_ghost", os.path.join(pages, exp_id + "_ghost.html"),
                              title + ", ghost mode")
                plot += f", [ghost mode](results/{exp_id}_ghost.html)"
        rows_out.append((title, chapter, cell, command, plot))

    # --- timing ---
    if args.no_timing and not args.figures_only:
        fail("--no-timing only with --figures-only: docs/results.md needs the timing row")
    if not args.no_timing:
        timing_rows(runner, args, figure, rows_out)

    baseline_tables, kalman_lines = baselines(runner, figure)

    with open(os.path.join(ROOT, args.figures), "w") as f:
        json.dump({"figures": figures}, f, indent=1)
        f.write("\n")
    print(f"results.py: {len(figures)} figures in {args.figures}")
    if not args.figures_only:
        write_page(args, pages, rows_out, baseline_tables, kalman_lines, dirty)


def timing_rows(runner, args, figure, rows_out):
    _, timing = timing_row(runner, args.timing_seconds)
    figure("timing.control_period_mean_ms", timing["control_period_mean_ms"], "ms", "lower")
    figure("timing.control_period_error_max_us", timing["control_period_error_max_us"], "us")
    figure("timing.control_overruns", timing["control_overruns"], "")
    timing_cell = (f"over {args.timing_seconds:g} s ({timing['control_activations']} cycles): mean "
                   f"period {timing['control_period_mean_ms']:.3f} ms, p99 period error "
                   f"{timing['control_period_error_p99_us'] / 1000:.2f} ms, max "
                   f"{timing['control_period_error_max_us'] / 1000:.2f} ms, "
                   f"{timing['control_overruns']} overruns, execution p99 "
                   f"{timing['control_exec_p99_us']:.0f} µs; supervisor mean "
                   f"{timing['supervisor_period_mean_ms']:.3f} ms, max error "
                   f"{timing['supervisor_period_error_max_us'] / 1000:.2f} ms "
                   f"({'SCHED_FIFO' if timing['realtime'] else 'not real-time: no privileges'}"
                   f"{', PREEMPT_RT' if timing['preempt_rt'] else ', not PREEMPT_RT'})")
    rows_out.append(("Timing: 52 ms control, 100 ms supervisor (§4.2)",
                     "the period is \"virtually equal to 52 ms\"", timing_cell,
                     f"`diffctl run --script {CHAPTER}timing.yaml --duration "
                     f"{args.timing_seconds:g} --summary out/timing.json`", "—"))


def baselines(runner, figure):
    baseline_tables = []
    for scen_id, mode, calibrated in BASELINE_SCENARIOS:
        scenario = CHAPTER + scen_id + ".yaml"
        lines = []
        for label, sets in BASELINE_VARIANTS:
            if sets is None and label == "other planner mode":
                other = "ghost" if mode == "chapter" else "chapter"
                label, sets = f"planner.mode: {other}", [f"planner.mode={other}"]
            elif sets is None:
                flag = "false" if calibrated else "true"
                label = "nominal geometry" if calibrated else "calibrated speeds"
                sets = [f"controller.calibrated_speeds={flag}"]
            stats = runner.seeds_run(f"base_{scen_id}_{len(lines)}", scenario, sets)
            cells = [spread_cell(stats.get(k)) for k, _ in BASELINE_METRICS]
            aborts = stats.get("aborts", {}).get("max", 0) or 0
            lines.append((label, sets, cells, aborts))
            key = figure_key(label)
            figure(f"baseline.{scen_id}.{key}.rms_cross_track_m",
                   (stats.get("rms_cross_track_m") or {}).get("mean"), "m")
        baseline_tables.append((scen_id, mode, calibrated, lines))
    # The filters on the Kalman scenario: the chapter's 3-state one, the bias one, none.
    kalman_lines = []
    for label, sets in [("3-state filter (the file)", []), ("bias filter", ["ekf.model=bias"]),
                        ("odometry only", ["vision.enabled=false"])]:
        stats = runner.seeds_run(f"base_kalman_1_{len(kalman_lines)}", CHAPTER + "kalman_1.yaml", sets)
        kalman_lines.append((label, sets, [spread_cell(stats.get("ekf_rmse_xy_m")),
                                           spread_cell(stats.get("ekf_max_error_xy_m")),
                                           spread_cell(stats.get("rms_cross_track_m"))]))
    return baseline_tables, kalman_lines


def write_page(args, pages, rows_out, baseline_tables, kalman_lines, dirty):
    commit = git("rev-parse", "--short", "HEAD")
    out = []
    w = out.append
    w("# Results: the chapter's experiments, reproduced\n")
    w("<!-- Generated by tools/results.py (./dev results). Do not edit by hand. -->\n")
    w(f"Generated {datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} "
      f"from commit {commit}{' with local changes' if dirty else ''} on {platform.machine()} "
      f"Linux {platform.release()}, {os.cpu_count()} CPUs. Each row's command reproduces it; the "
      f"simulated rows are deterministic (the scenario's seed), the timing row depends on the "
      f"machine. `ctest -R ChapterScenarios` checks the qualitative results "
      f"(tests/runtime/chapter_scenarios_test.cc).\n")
    w("## The experiments\n")
    w("\"The chapter\" is what the chapter reports: its numbers where it gives one "
      "(\"≤ 2 cm\", \"1–2 cm\", \"virtually equal to 52 ms\"), otherwise what its plots "
      "show. The chapter's robot, cable and field coordinates are not given as numbers: each "
      "scenario file says what it assumes. Plots: `diffctl report` of the run's log "
      "(docs/report.md).\n")
    w("| experiment | the chapter | diffctl | reproduce | plots |")
    w("|---|---|---|---|---|")
    for title, chapter, cell, command, plot in rows_out:
        w(f"| {title} | {chapter} | {cell} | {command} | {plot} |")
    w("")
    w("## Baselines, on the same scenarios\n")
    w(f"Each row changes one thing from the scenario file and runs {args.seeds} seeds "
      f"(`diffctl sim FILE --seeds {args.seeds} --set ...`): mean, and min–max over the seeds. "
      f"Cross-track is the true robot's distance to the commanded path; the estimate RMS is the "
      f"filter's error against the truth.\n")
    w("How to read them:\n")
    w("- *odometry only* turns the camera off. Where the simulated wheels have the nominal "
      "radii (set_point; the Kalman runs, with a little slip) odometry alone is better than the "
      "camera over runs this short; where they are 0.2–1 % off (the field cases, the tuning "
      "study) or a wheel is held, it drifts. The camera is what bounds the error over time.")
    w("- *pure_pursuit* has no K_y: its rows are the same for every tuning file.")
    w("- *adaptation off* changes little on the nominal robot, whose model is right; the 1.5× "
      "mass and inertia rows show what the adaptation is for (the field cases), and where it "
      "does harm: with the wheel held, the heavy robot does worse with adaptation than without "
      "(set_velocity_blocked_covered).")
    w("- *nominal geometry* / *calibrated speeds* switch `controller.calibrated_speeds` "
      "(docs/dynamics.md); *planner.mode* switches between the chapter's jumping virtual "
      "points and the ghost.\n")
    for scen_id, mode, calibrated, lines in baseline_tables:
        speeds = "calibrated speeds" if calibrated else "nominal geometry"
        w(f"### {scen_id} (the file: planner mode {mode}, {speeds})\n")
        w("| variant | " + " | ".join(name for _, name in BASELINE_METRICS) + " | aborts |")
        w("|---|" + "---|" * len(BASELINE_METRICS) + "---|")
        for label, sets, cells, aborts in lines:
            set_text = " ".join(f"`--set {s}`" for s in sets) or "—"
            w(f"| {label} ({set_text}) | " + " | ".join(cells) + f" | {aborts:g} |")
        w("")
    w("### kalman_1: the filters\n")
    w("| filter | estimate RMS | estimate max | RMS cross-track |")
    w("|---|---|---|---|")
    for label, sets, cells in kalman_lines:
        set_text = " ".join(f"`--set {s}`" for s in sets) or "—"
        w(f"| {label} ({set_text}) | " + " | ".join(cells) + " |")
    w("")
    w(DISCUSSION)
    with open(os.path.join(ROOT, args.docs, "results.md"), "w") as f:
        f.write("\n".join(out))
    print(f"results.py: {os.path.join(args.docs, 'results.md')}, {len(rows_out)} experiments, "
          f"{sum(len(t[3]) for t in baseline_tables) + len(kalman_lines)} baselines, plots in "
          f"{pages}/")


if __name__ == "__main__":
    main()
