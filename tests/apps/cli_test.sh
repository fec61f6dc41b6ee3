#!/usr/bin/env bash
# The diffctl CLI: help, version, sim outputs, and errors that name what was
# wrong with a non-zero exit. Usage: cli_test.sh BUILD/bin/diffctl
set -u
bin=$1
cd "$(dirname "$0")/../.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
passes=0
check() {  # name, condition (as a command)
  if eval "$2"; then passes=$((passes + 1)); else echo "FAIL: $1"; failures=$((failures + 1)); fi
}

"$bin" --help > "$tmp/help" 2>&1
check "help exits 0" "[ $? -eq 0 ]"
check "help lists sim" "grep -q 'sim' '$tmp/help'"
check "help lists check" "grep -q 'check' '$tmp/help'"
"$bin" sim --help > "$tmp/simhelp" 2>&1
check "sim --help names --log and --summary" "grep -q -- '--log' '$tmp/simhelp' && grep -q -- '--summary' '$tmp/simhelp'"
check "version" "\"$bin\" --version | grep -q 'diffctl [0-9]'"

"$bin" sim scenarios/demo/square_trajectory.yaml --log "$tmp/log.csv" --summary "$tmp/s.json" -q
check "sim exits 0" "[ $? -eq 0 ]"
"$bin" report "$tmp/log.csv" -o "$tmp/report.html" --summary "$tmp/s.json" --title 'square <1>' -q
check "report writes a page with its plots and the summary" "[ $? -eq 0 ] && [ \$(grep -c '<svg' '$tmp/report.html') -eq 10 ] && [ \$(grep -c '</svg>' '$tmp/report.html') -eq 10 ] && grep -q 'rms_cross_track_m' '$tmp/report.html' && grep -q '<h1>square &lt;1&gt;</h1>' '$tmp/report.html'"
printf 't,x\n0,1\n0.1\n' > "$tmp/short.csv"
"$bin" report "$tmp/short.csv" -o "$tmp/r.html" > "$tmp/out" 2> "$tmp/err"
check "report of a malformed log exits non-zero and names file and line" "[ $? -ne 0 ] && grep -q 'short.csv:3: 1 field, the header has 2' '$tmp/err'"
"$bin" report "$tmp/log.csv" > "$tmp/out" 2> "$tmp/err"
check "report without -o exits non-zero" "[ $? -ne 0 ] && grep -q -- '--output is required' '$tmp/err'"
check "log header has the docs/log.md columns" "head -1 '$tmp/log.csv' | grep -q '^t,x,y,h,x_est,y_est,h_est,p_xx,p_xy,p_xh,p_yy,p_yh,p_hh,x_ref,y_ref,h_ref,e_x,e_y,e_h,v_ref,w_ref,v_d,w_d,v,w,tau_l,tau_r,duty_l,duty_r,theta_1,theta_2,theta_3,theta_4,vision,mode'"
check "one log row per cycle" "[ \$((\$(wc -l < '$tmp/log.csv') - 1)) -eq \$(grep -o '\"cycles\": [0-9]*' '$tmp/s.json' | grep -o '[0-9]*$') ]"
for key in rms_cross_track_m max_cross_track_m final_position_error_m final_heading_error_rad ekf_rmse_xy_m ekf_nees_mean cycles wall_s sim_s realtime_factor; do
  check "summary has $key" "grep -q '\"$key\"' '$tmp/s.json'"
done

printf 'duration: 5\ncontroler: {kx: 1}\n' > "$tmp/bad.yaml"
"$bin" sim "$tmp/bad.yaml" > "$tmp/out" 2> "$tmp/err"
check "bad scenario exits non-zero" "[ $? -ne 0 ]"
check "bad scenario names file, line and key" "grep -q 'bad.yaml:2' '$tmp/err' && grep -q 'controler' '$tmp/err'"
printf 'duration: 5\ncommands:\n  - {t: 0, cmd: set_velocity, v: 9, angle: 0}\n' > "$tmp/fast.yaml"
"$bin" check "$tmp/fast.yaml" > "$tmp/out" 2> "$tmp/err"
check "out-of-range command exits non-zero" "[ $? -ne 0 ]"
check "out-of-range command names the limit" "grep -q 'limits.v_max' '$tmp/err'"
"$bin" check scenarios/demo/figure_eight.yaml > "$tmp/out" 2>&1
check "check accepts a good scenario" "[ $? -eq 0 ] && grep -q ': ok' '$tmp/out'"
"$bin" check --config profiles/rac.yaml > "$tmp/out" 2>&1
check "check --config accepts rac.yaml" "[ $? -eq 0 ]"
"$bin" sim scenarios/demo/straight_offset.yaml --set controller.bandwidth=2.5 --set plant.initial_pose="[0, 0.2, 0]" -q --summary "$tmp/set.json"
check "sim --set runs" "[ $? -eq 0 ] && grep -q '\"rms_cross_track_m\"' '$tmp/set.json'"
"$bin" sim scenarios/demo/straight_offset.yaml --set controller.kx=-1 > "$tmp/out" 2> "$tmp/err"
check "sim --set with a bad value exits non-zero and names the key" "[ $? -ne 0 ] && grep -q -- '--set controller.kx=-1: controller.kx: out of range' '$tmp/err'"
# sim --seeds N: each top-level metric's spread over the runs.
spread_ok() {  # file, key: mean, min, max, std and median, min <= median, mean <= max, std >= 0
  awk -v key="\"$2\":" '$1 == key && $2 == "{" {f = 1; next}
    f && /^  }/ {f = 0}
    f {gsub(/[",:]/, ""); v[$1] = $2; n[$1] = 1}
    END {exit !(n["mean"] && n["min"] && n["max"] && n["std"] && n["median"] &&
                v["min"] + 0 <= v["mean"] + 0 && v["mean"] + 0 <= v["max"] + 0 &&
                v["min"] + 0 <= v["median"] + 0 && v["median"] + 0 <= v["max"] + 0 && v["std"] + 0 >= 0)}' "$1"
}
"$bin" sim scenarios/demo/straight_offset.yaml --seeds 3 > "$tmp/seeds.json" 2> "$tmp/err"
check "sim --seeds 3 exits 0 with 3 runs" "[ $? -eq 0 ] && grep -q '\"runs\": 3' '$tmp/seeds.json'"
check "sim --seeds 3: rms_cross_track_m has mean, min, max, std, median in order" "spread_ok '$tmp/seeds.json' rms_cross_track_m"
check "sim --seeds 3: the keys come mean, min, max first (./dev bench reads them by position)" "grep -A3 '\"rms_cross_track_m\": {' '$tmp/seeds.json' | tr -d ' ' | cut -d: -f1 | tr '\n' ' ' | grep -q '\"rms_cross_track_m\" \"mean\" \"min\" \"max\"'"
check "sim --seeds 3: a constant metric has std 0" "grep -A4 '\"physics_steps\": {' '$tmp/seeds.json' | grep -q '\"std\": 0.0'"
check "sim --seeds: no bar when stderr is not a terminal" "! grep -q '%' '$tmp/err'"
"$bin" sim scenarios/demo/straight_offset.yaml --seeds 3 --jobs 1 > "$tmp/seeds1.json" 2> /dev/null
check "sim --seeds --jobs 1 gives the same spread" "[ $? -eq 0 ] && [ \"\$(grep -A5 '\"rms_cross_track_m\"' '$tmp/seeds.json')\" = \"\$(grep -A5 '\"rms_cross_track_m\"' '$tmp/seeds1.json')\" ]"
"$bin" sim scenarios/demo/straight_offset.yaml --seeds 3 --progress -q > "$tmp/out" 2> "$tmp/err"
check "sim --seeds --progress counts the runs to 100 %" "[ $? -eq 0 ] && [ ! -s '$tmp/out' ] && grep '%' '$tmp/err' | tail -1 | grep -q '3/3 runs  100 %'"
"$bin" sim scenarios/demo/straight_offset.yaml --seeds 1 > "$tmp/out" 2> /dev/null
check "sim --seeds 1 is a batch of one run (std null)" "[ $? -eq 0 ] && grep -q '\"runs\": 1' '$tmp/out' && grep -A4 '\"rms_cross_track_m\": {' '$tmp/out' | grep -q '\"std\": null'"
for n in 0 -2; do
  "$bin" sim scenarios/demo/straight_offset.yaml --seeds "$n" > "$tmp/out" 2> "$tmp/err"
  check "sim --seeds $n exits non-zero naming --seeds" "[ $? -ne 0 ] && grep -q -- '--seeds: the number of runs must be a whole number from 1' '$tmp/err' && [ ! -s '$tmp/out' ]"
done
"$bin" sim scenarios/demo/straight_offset.yaml --seeds 3 --jobs 0 > "$tmp/out" 2> "$tmp/err"
check "sim --jobs 0 exits non-zero naming --jobs" "[ $? -ne 0 ] && grep -q -- '--jobs' '$tmp/err'"
"$bin" sim scenarios/demo/straight_offset.yaml --seeds 2 --log "$tmp/x.csv" > "$tmp/out" 2> "$tmp/err"
check "sim --seeds with --log is refused" "[ $? -ne 0 ] && grep -q -- '--log writes one run' '$tmp/err'"
# sim's progress: forced with --progress (plain lines when stderr is not a terminal), else none.
"$bin" sim scenarios/demo/straight_offset.yaml --progress -q > "$tmp/out" 2> "$tmp/err"
check "sim --progress writes progress on stderr ending at 100 %" "[ $? -eq 0 ] && [ ! -s '$tmp/out' ] && grep -q '%' '$tmp/err' && grep '%' '$tmp/err' | tail -1 | grep -q '20.0/20.0 s  100 %'"
check "sim --progress: the simulated time grows from line to line" "grep -o '[0-9.]*/20.0 s' '$tmp/err' | cut -d/ -f1 | awk 'NR > 1 && \$1 <= prev {bad = 1} {prev = \$1} END {exit bad || NR < 2}'"
"$bin" sim scenarios/demo/straight_offset.yaml > "$tmp/out" 2> "$tmp/err"
check "sim without --progress, stderr not a terminal: no bar" "[ $? -eq 0 ] && ! grep -q '%' '$tmp/err' && ! grep -q \$'\\r' '$tmp/err'"
"$bin" sim scenarios/demo/straight_offset.yaml --progress --no-progress > "$tmp/out" 2> "$tmp/err"
check "sim --progress with --no-progress is refused" "[ $? -ne 0 ] && grep -q -- '--progress excludes --no-progress' '$tmp/err'"
"$bin" sim --help > "$tmp/simhelp" 2>&1
check "sim --help names --seeds' spread, --jobs and --progress" "grep -q 'std (sample standard deviation)' '$tmp/simhelp' && grep -q -- '--jobs' '$tmp/simhelp' && grep -q -- '--no-progress' '$tmp/simhelp'"
"$bin" tune --config profiles/r0.yaml > "$tmp/tune" 2>&1
check "tune --config exits 0" "[ $? -eq 0 ]"
check "tune names the binding bound and the gains" "grep -q 'inner loop.*<- binding' '$tmp/tune' && grep -q 'ω_n = 6 rad/s' '$tmp/tune' && grep -q 'K_y = ω_n²/v² = 144' '$tmp/tune'"
check "tune predicts a step" "grep -q 'predicted step' '$tmp/tune'"
"$bin" tune --scenario scenarios/bench/step_offset.yaml > "$tmp/tune2" 2>&1
check "tune --scenario measures" "[ $? -eq 0 ] && grep -q 'measured in lockstep' '$tmp/tune2' && grep -q 'settles in 0.540 s (predicted' '$tmp/tune2'"
"$bin" tune --scenario scenarios/bench/step_offset.yaml --search --set sim.x=1 > "$tmp/out" 2> "$tmp/err"
check "tune --set with a bad key exits non-zero" "[ $? -ne 0 ] && grep -q 'unknown section' '$tmp/err'"
"$bin" tune --config profiles/r0.yaml --set controller.kx=1 > "$tmp/out" 2> "$tmp/err"
check "tune --set without a scenario is refused" "[ $? -ne 0 ] && grep -q -- '--set applies to --scenario' '$tmp/err'"
"$bin" tune --search > "$tmp/out" 2> "$tmp/err"
check "tune --search needs a scenario" "[ $? -ne 0 ] && grep -q -- '--search needs --scenario' '$tmp/err'"
"$bin" tune --scenario scenarios/bench/step_offset.yaml --search --set planner.speed=0.3 > "$tmp/search" 2>&1
check "tune --search prints a snippet" "[ $? -eq 0 ] && grep -q '<- best' '$tmp/search' && grep -q '^  bandwidth: ' '$tmp/search' && grep -q '^  damping: ' '$tmp/search'"
"$bin" run --duration 3 --listen 127.0.0.1:0 --no-http --log "$tmp/run.csv" --summary "$tmp/run.json" -q > "$tmp/runout" 2> "$tmp/runerr"
check "run --duration 3 exits 0" "[ $? -eq 0 ]"
check "run prints the timing table" "grep -q 'control ' '$tmp/runout' && grep -q 'wake min' '$tmp/runout'"
check "run's log has a row per control period (52 ms: about 57 in 3 s)" "[ \$((\$(wc -l < '$tmp/run.csv') - 1)) -ge 50 ] && [ \$((\$(wc -l < '$tmp/run.csv') - 1)) -le 60 ]"
check "run's log rows are one period apart, but for counted overruns" "awk -F, 'NR > 2 && \$1 - prev > 0.078 {gaps++} NR > 1 {prev = \$1} END {print gaps + 0}' '$tmp/run.csv' | { read g; o=\$(grep -A2 '\"control\"' '$tmp/run.json' | grep -o '\"overruns\": [0-9]*' | grep -o '[0-9]*\$'); [ \"\$g\" -le \"\${o:-0}\" ]; }"
check "run's summary has per-task timing" "grep -q '\"wake_latency\"' '$tmp/run.json' && grep -q '\"telemetry\"' '$tmp/run.json'"
"$bin" run --duration 0.5 --no-listen --no-http --log "$tmp/companion.csv" -q > /dev/null 2>&1
check "run writes the log's companion JSON" "[ -s '$tmp/companion.json' ] && grep -q '\"timing\"' '$tmp/companion.json'"
"$bin" rt-bench --rate 500 --seconds 0.5 > "$tmp/rt.json" 2> /dev/null
check "rt-bench prints JSON stats" "[ $? -eq 0 ] && grep -q '\"p99_us\"' '$tmp/rt.json' && grep -q '\"activations\"' '$tmp/rt.json'"
for key in rate_hz samples overruns policy preempt_rt latency_us period_error_us exec_us p999; do
  check "rt-bench JSON has \"$key\"" "grep -q '\"$key\"' '$tmp/rt.json'"
done
"$bin" rt-bench --rate 500 --seconds 0.2 --policy other > "$tmp/rt_other.json" 2> /dev/null
check "rt-bench --policy other runs SCHED_OTHER" "grep -q '\"policy\": \"other\"' '$tmp/rt_other.json'"
"$bin" rt-bench --policy round-robin > /dev/null 2>&1
check "rt-bench rejects an unknown --policy" "[ $? -ne 0 ]"
# diffctl send against a running diffctl run on an ephemeral loopback port.
"$bin" run --duration 8 --listen 127.0.0.1:0 --http 127.0.0.1:0 --summary "$tmp/srv.json" > "$tmp/srvout" 2> "$tmp/srverr" &
srv=$!
port=""
for _ in $(seq 100); do
  port=$(grep -o 'commands on 127.0.0.1:[0-9]*' "$tmp/srverr" | grep -o '[0-9]*$' || true)
  [ -n "$port" ] && "$bin" send --to "127.0.0.1:$port" status > /dev/null 2>&1 && break
  sleep 0.05
done
check "run says where it listens" "[ -n '$port' ]"
"$bin" send --to "127.0.0.1:$port" status > "$tmp/st" 2>&1
check "send status prints the pose and mode" "[ $? -eq 0 ] && grep -q '^estimate' '$tmp/st' && grep -q 'mode idle' '$tmp/st'"
"$bin" send --to "127.0.0.1:$port" --raw status > "$tmp/st" 2>&1
check "send --raw status prints the reply JSON" "grep -q '\"ok\":true' '$tmp/st' && grep -q '\"timing\"' '$tmp/st'"
"$bin" send --to "127.0.0.1:$port" set-point 0.2 0.1 > "$tmp/sp" 2>&1
check "send set-point: ok, exit 0" "[ $? -eq 0 ] && grep -qx 'ok' '$tmp/sp'"
"$bin" send --to "127.0.0.1:$port" set-point 50 0 > "$tmp/sp" 2>&1
check "send: an error reply exits 1 with the server's reason" "[ $? -eq 1 ] && grep -q 'outside the field' '$tmp/sp'"
"$bin" send --to "127.0.0.1:$port" set-velocity 0.1 -1.5 > "$tmp/sv" 2>&1
check "send set-velocity with a negative angle" "[ $? -eq 0 ]"
"$bin" send --to "127.0.0.1:$port" --json '{"cmd":"halt","id":42}' --raw > "$tmp/h" 2>&1
check "send --json sends a raw line, the id comes back" "grep -q '\"id\":42' '$tmp/h'"
"$bin" send --to "127.0.0.1:$port" set-point 1 abc > "$tmp/bad" 2>&1
check "send: a bad number exits 1 before sending" "[ $? -eq 1 ] && grep -q \"Y must be a finite number, got 'abc'\" '$tmp/bad'"
"$bin" send --to "127.0.0.1:$port" fly 1 > "$tmp/bad" 2>&1
check "send: an unknown command lists the known ones" "[ $? -eq 1 ] && grep -q 'known: set-velocity' '$tmp/bad'"
kill -INT "$srv"; wait "$srv"
check "run stops on SIGINT with exit 0" "[ $? -eq 0 ]"
# set-point and set-velocity queued; a set-velocity still queued when the halt came is dropped.
check "run's summary counts the clients' commands" "awk '/\"commands_from_server\"|\"commands_discarded_by_halt\"/ {gsub(/,/, \"\"); n += \$2} END {exit n != 2}' '$tmp/srv.json'"
"$bin" send --to 127.0.0.1:1 status > "$tmp/bad" 2>&1
check "send: no server exits 2 and says so" "[ $? -eq 2 ] && grep -q 'cannot connect to 127.0.0.1:1' '$tmp/bad'"
"$bin" run --duration 1 --listen 0.0.0.0:0 --no-http -q > "$tmp/out" 2>&1
check "run off loopback without a token is refused" "[ $? -ne 0 ] && grep -q 'needs --token' '$tmp/out'"
# diffctl replay of a short lockstep log.
"$bin" sim scenarios/demo/square_trajectory.yaml --log "$tmp/f8.csv" -q > /dev/null 2>&1
"$bin" replay "$tmp/f8.csv" --http 127.0.0.1:0 --duration 0.5 > "$tmp/rp" 2> "$tmp/rperr"
check "replay serves a log and stops" "[ $? -eq 0 ] && grep -q 'replaying' '$tmp/rperr' && grep -q 'frames sent' '$tmp/rp'"
"$bin" replay /nonexistent.csv > "$tmp/out" 2>&1
check "replay of a missing log exits non-zero" "[ $? -ne 0 ]"
printf 't,x\n1,2\n0,3\n' > "$tmp/bad.csv"
"$bin" replay "$tmp/bad.csv" --http 127.0.0.1:0 --duration 0.2 > "$tmp/out" 2>&1
check "replay of a malformed log names the line" "[ $? -ne 0 ] && grep -q 'bad.csv:3' '$tmp/out'"
"$bin" sim /nonexistent.yaml > "$tmp/out" 2>&1
check "missing file exits non-zero" "[ $? -ne 0 ]"

echo "$passes passed, $failures failed"
[ "$failures" -eq 0 ]
