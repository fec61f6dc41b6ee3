#!/usr/bin/env bash
# tools/bench_results.py on small synthetic inputs in a temp dir: the figures of
# results.json (Google Benchmark iterations and aggregates, a sim summary, an
# out/bench_figures_*.json), the table, --compare's ratios and verdicts, and
# exit 2 naming the file for a malformed one. Usage: bench_results_test.sh
set -u
cd "$(dirname "$0")/../.." || exit 1
script=$PWD/tools/bench_results.py
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
passes=0
check() {  # name, condition (as a command)
  if eval "$2"; then passes=$((passes + 1)); else echo "FAIL: $1"; failures=$((failures + 1)); fi
}
# value NAME [FIELD]: a figure's field (default value) from $tmp/results.json, as Python prints it
# (read once into $tmp/fields: one "NAME FIELD VALUE" line each).
value() {
  awk -v n="$1" -v f="${2:-value}" '$1 == n && $2 == f { print $3 }' "$tmp/fields"
}

mkdir -p "$tmp/out"
cat > "$tmp/out/bench.json" <<'EOF'
{
  "context": {"date": "2026-01-01T00:00:00+00:00", "host_name": "secret-host", "num_cpus": 2},
  "benchmarks": [
    {"name": "BM_Fast", "run_name": "BM_Fast", "run_type": "iteration", "repetitions": 1,
     "repetition_index": 0, "threads": 1, "iterations": 1000, "real_time": 100.0, "cpu_time": 90.0,
     "time_unit": "ns", "items_per_second": 1.0e7},
    {"name": "BM_Rep/1", "run_name": "BM_Rep/1", "run_type": "iteration", "repetitions": 2,
     "repetition_index": 0, "threads": 1, "iterations": 10, "real_time": 2.0, "cpu_time": 2.0,
     "time_unit": "us", "frames": 5},
    {"name": "BM_Rep/1", "run_name": "BM_Rep/1", "run_type": "iteration", "repetitions": 2,
     "repetition_index": 1, "threads": 1, "iterations": 10, "real_time": 3.0, "cpu_time": 3.0,
     "time_unit": "us", "frames": 5},
    {"name": "BM_Rep/1_mean", "run_name": "BM_Rep/1", "run_type": "aggregate", "repetitions": 2,
     "threads": 1, "aggregate_name": "mean", "aggregate_unit": "time", "iterations": 2,
     "real_time": 2.5, "cpu_time": 2.4, "time_unit": "us", "frames": 5},
    {"name": "BM_Rep/1_stddev", "run_name": "BM_Rep/1", "run_type": "aggregate", "repetitions": 2,
     "threads": 1, "aggregate_name": "stddev", "aggregate_unit": "time", "iterations": 2,
     "real_time": 0.7, "cpu_time": 0.7, "time_unit": "us", "frames": 0}
  ]
}
EOF
cat > "$tmp/out/bench_figure_eight.json" <<'EOF'
{"rms_cross_track_m": 0.001, "cycles": 11539, "wall_s": 0.03, "sim_s": 600.0, "realtime_factor": 21000.5}
EOF
cat > "$tmp/out/bench_ekf_figure_eight.json" <<'EOF'
{"runs": 20, "ekf_rmse_xy_m": {"mean": 0.0023, "min": 0.0015, "max": 0.0051}}
EOF
cat > "$tmp/out/bench_board.json" <<'EOF'
{"duty_gap_ms": {"count": 2999, "min": 8.9, "mean": 10.0, "p50": 10.01, "p99": 11.02, "p999": 11.5, "max": 12.3,
                 "over_2_periods": 0, "expect_period": 10.0},
 "command_latency_us": {"min": 900.0, "mean": 5100.0, "p99": 10400.0, "p999": 10900.0, "max": 12500.0, "count": 540},
 "board": {"host_bad_frames": 0, "board_rx_errors": 0, "duty_sent": 3000, "duty_dropped": 0,
           "duty_not_applied": 1, "duty_received": 3000, "watchdog_trips": 0},
 "commands": {"sent": 540, "ok": 540, "refused": 0},
 "tracking": {"board_rms_ey_m": 3e-05, "board_max_ey_m": 0.0002, "sim_rms_ey_m": 1e-05,
              "sim_max_ey_m": 5e-05, "ratio": 3.0, "final_truth": [0, 0, 0.78],
              "final_estimate": [0.001, 0, 0.78], "drift_m": 0.001},
 "seconds": 30}
EOF
cat > "$tmp/out/bench_figures_x.json" <<'EOF'
{"figures": {"x.chapter.latency_ms": {"value": 12.5, "unit": "ms", "better": "lower", "target": 10, "group": "chapter"}}}
EOF

python3 "$script" --root "$tmp" --out-dir "$tmp/out" --out "$tmp/results.json" > "$tmp/table" 2> "$tmp/err"
check "collect exits 0" "[ $? -eq 0 ] && [ -s '$tmp/results.json' ]"
python3 -c 'import json, sys
for n, f in json.load(open(sys.argv[1]))["figures"].items():
    for k, v in f.items():
        print(n, k, v)' "$tmp/results.json" > "$tmp/fields" 2> /dev/null
check "gbench real_time in ns" "[ \"\$(value gbench.BM_Fast.real_ns)\" = 100.0 ]"
check "gbench cpu_time in ns" "[ \"\$(value gbench.BM_Fast.cpu_ns)\" = 90.0 ]"
check "gbench items_per_second" "[ \"\$(value gbench.BM_Fast.items_per_second)\" = 10000000.0 ]"
check "gbench aggregates: the mean, us to ns" "[ \"\$(value gbench.BM_Rep/1.real_ns)\" = 2500.0 ] && [ \"\$(value gbench.BM_Rep/1.cpu_ns)\" = 2400.0 ]"
check "gbench user counter" "[ \"\$(value gbench.BM_Rep/1.frames)\" = 5.0 ]"
check "gbench lower is better" "[ \"\$(value gbench.BM_Fast.real_ns better)\" = lower ]"
check "summary figure with target" "[ \"\$(value scenario.figure_eight_600s.realtime_factor)\" = 21000.5 ] && [ \"\$(value scenario.figure_eight_600s.realtime_factor target)\" = 20000.0 ] && [ \"\$(value scenario.figure_eight_600s.realtime_factor better)\" = higher ]"
check "summary cycles" "[ \"\$(value scenario.figure_eight_600s.cycles)\" = 11539 ]"
check "seeds summary: mean, min, max" "[ \"\$(value ekf.ekf_figure_eight.ekf_rmse_xy_m.mean)\" = 0.0023 ] && [ \"\$(value ekf.ekf_figure_eight.ekf_rmse_xy_m.max)\" = 0.0051 ]"
check "bench_figures_*.json merged as-is" "[ \"\$(value x.chapter.latency_ms)\" = 12.5 ] && [ \"\$(value x.chapter.latency_ms group)\" = chapter ]"
check "board: DUTY gaps, target 0 over 2 periods" "[ \"\$(value board.duty_gap_ms.p99)\" = 11.02 ] && [ \"\$(value board.duty_gap_ms.over_2_periods target)\" = 0 ] && grep -E '^board +board\\.duty_gap_ms\\.over_2_periods +0 +<= 0 +yes\$' '$tmp/table' > /dev/null"
check "board: command latency p99 against 11 ms" "[ \"\$(value board.command_latency_us.p99)\" = 10400.0 ] && [ \"\$(value board.command_latency_us.p99 target)\" = 11000.0 ] && [ \"\$(value board.command_latency_us.count)\" = 540 ]"
check "board: link counters" "[ \"\$(value board.link.duty_not_applied)\" = 1 ] && [ \"\$(value board.link.bad_frames better)\" = lower ]"
check "board: tracking ratio, a missed target" "[ \"\$(value board.tracking.board_rms_ey_m)\" = 3e-05 ] && grep -E '^board +board\\.tracking\\.ratio +3 +x +<= 2 +NO\$' '$tmp/table' > /dev/null"
check "missing inputs are skipped" "[ -z \"\$(value rt.latency_us.p99)\" ] && ! grep -q 'rt\\.' '$tmp/table'"
check "results have machine, compiler, commit, date" "python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); assert {\"machine\", \"compiler\", \"commit\", \"date\"} <= set(d); assert \"dirty\" in d[\"commit\"]; assert d[\"machine\"][\"cores\"] >= 1' '$tmp/results.json'"
check "no host name in results" "! grep -qi 'host' '$tmp/results.json' && ! grep -q 'secret-host' '$tmp/results.json'"
check "table row: group, name, value, unit, target, met" "grep -E '^scenario +scenario\\.figure_eight_600s\\.realtime_factor +21000 +x +>= 20000 +yes\$' '$tmp/table' > /dev/null"
check "table marks a missed target" "grep -E '^chapter +x\\.chapter\\.latency_ms +12\\.5 +ms +<= 10 +NO\$' '$tmp/table' > /dev/null"

# --compare: a lower-is-better figure 2x worse, one better, one within 5 %, a higher-is-better one worse.
cat > "$tmp/old.json" <<'EOF'
{"figures": {
  "a.worse_ns": {"value": 10, "unit": "ns", "better": "lower"},
  "b.better_ms": {"value": 8, "unit": "ms", "better": "lower"},
  "c.same_x": {"value": 100, "unit": "x", "better": "higher"},
  "d.rate_x": {"value": 100, "unit": "x", "better": "higher"},
  "e.gone": {"value": 1, "unit": "", "better": "lower"}}}
EOF
cat > "$tmp/new.json" <<'EOF'
{"figures": {
  "a.worse_ns": {"value": 20, "unit": "ns", "better": "lower"},
  "b.better_ms": {"value": 4, "unit": "ms", "better": "lower"},
  "c.same_x": {"value": 104, "unit": "x", "better": "higher"},
  "d.rate_x": {"value": 50, "unit": "x", "better": "higher"},
  "f.added": {"value": 1, "unit": "", "better": "lower"}}}
EOF
python3 "$script" --root "$tmp" --compare "$tmp/old.json" "$tmp/new.json" > "$tmp/cmp" 2> "$tmp/err"
check "compare exits 0" "[ $? -eq 0 ]"
check "2x worse lower-is-better: ratio 2 and worse" "grep -E '^a\\.worse_ns +10 +20 +ns +2\\.000 +worse\$' '$tmp/cmp' > /dev/null"
check "halved lower-is-better: ratio 0.5 and better" "grep -E '^b\\.better_ms +8 +4 +ms +0\\.500 +better\$' '$tmp/cmp' > /dev/null"
check "within 5 %: same" "grep -E '^c\\.same_x +100 +104 +x +1\\.040 +same\$' '$tmp/cmp' > /dev/null"
check "higher-is-better halved: worse" "grep -E '^d\\.rate_x .* 0\\.500 +worse\$' '$tmp/cmp' > /dev/null"
check "figures in one file only are listed" "grep -q 'only in old (1): e.gone' '$tmp/cmp' && grep -q 'only in new (1): f.added' '$tmp/cmp'"
check "compare sums up" "grep -q '4 figures in both: 1 better, 2 worse, 1 same' '$tmp/cmp'"
mkdir -p "$tmp/bench" && cp "$tmp/new.json" "$tmp/bench/results.json"
python3 "$script" --root "$tmp" --compare "$tmp/old.json" > "$tmp/cmp2" 2> "$tmp/err"
check "NEW defaults to ROOT/bench/results.json" "[ $? -eq 0 ] && grep -q '^new: .*/bench/results.json' '$tmp/cmp2' && diff <(sed 1,2d '$tmp/cmp') <(sed 1,2d '$tmp/cmp2') > /dev/null"

printf '{"figures": {"a": ' > "$tmp/broken.json"
python3 "$script" --root "$tmp" --compare "$tmp/broken.json" "$tmp/new.json" > "$tmp/out.txt" 2> "$tmp/err"
check "malformed OLD exits 2 and names the file" "[ $? -eq 2 ] && grep -q 'broken.json' '$tmp/err'"
echo '{"figures": {"a": {"value": "fast", "better": "lower"}}}' > "$tmp/novalue.json"
python3 "$script" --root "$tmp" --compare "$tmp/novalue.json" "$tmp/new.json" > "$tmp/out.txt" 2> "$tmp/err"
check "a figure without a numeric value exits 2 naming file and figure" "[ $? -eq 2 ] && grep -q \"novalue.json: figure 'a'\" '$tmp/err'"
python3 "$script" --root "$tmp" --compare "$tmp/old.json" "$tmp/missing.json" > "$tmp/out.txt" 2> "$tmp/err"
check "unreadable NEW exits 2 and names the file" "[ $? -eq 2 ] && grep -q 'missing.json: cannot read' '$tmp/err'"
echo '{"figures": []}' > "$tmp/out/bench_figures_bad.json"
python3 "$script" --root "$tmp" --out-dir "$tmp/out" --out "$tmp/r2.json" > "$tmp/out.txt" 2> "$tmp/err"
check "malformed bench_figures_*.json exits 2 and names the file" "[ $? -eq 2 ] && grep -q 'bench_figures_bad.json' '$tmp/err' && [ ! -e '$tmp/r2.json' ]"

echo "$passes passed, $failures failed"
[ "$failures" -eq 0 ]
