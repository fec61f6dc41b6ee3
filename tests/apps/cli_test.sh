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
printf 't,x\n0,1\n0.1\n0.2,1\n' > "$tmp/short.csv"
"$bin" report "$tmp/short.csv" -o "$tmp/r.html" > "$tmp/out" 2> "$tmp/err"
check "report of a malformed log exits non-zero and names file and line" "[ $? -ne 0 ] && grep -q 'short.csv:3: 1 field, the header has 2' '$tmp/err'"
# A log cut in its last row, as a run that stopped while writing leaves it: read without that row.
head -c -25 "$tmp/log.csv" > "$tmp/cut.csv"
"$bin" report "$tmp/cut.csv" -o "$tmp/cut.html" --no-summary > "$tmp/out" 2> "$tmp/err"
check "report of a log cut mid-row drops the row with a warning" "[ $? -eq 0 ] && grep -q \"warning: .*cut.csv:\$(wc -l < '$tmp/log.csv'): the last row is cut short\" '$tmp/err' && grep -q \"from \$((\$(wc -l < '$tmp/log.csv') - 2)) rows\" '$tmp/err'"
"$bin" replay "$tmp/cut.csv" --http 127.0.0.1:0 --duration 0.2 > "$tmp/out" 2> "$tmp/err"
check "replay of a log cut mid-row plays the rows before it" "[ $? -eq 0 ] && grep -q 'the last row is cut short' '$tmp/err' && grep -q 'replaying' '$tmp/err'"
# Outputs in folders that do not exist yet (a fresh checkout's out/): made.
"$bin" sim scenarios/demo/square_trajectory.yaml --log "$tmp/new/logs/sq.csv" --summary "$tmp/new/sums/sq.json" -q
check "sim makes the folders of --log and --summary" "[ $? -eq 0 ] && [ -s '$tmp/new/logs/sq.csv' ] && [ -s '$tmp/new/sums/sq.json' ]"
"$bin" report "$tmp/new/logs/sq.csv" -o "$tmp/new/pages/sq.html" -q
check "report makes the folder of -o" "[ $? -eq 0 ] && [ -s '$tmp/new/pages/sq.html' ]"
touch "$tmp/plainfile"
"$bin" sim scenarios/demo/straight_offset.yaml --log "$tmp/plainfile/x.csv" -q > "$tmp/out" 2> "$tmp/err"
check "sim: a log folder that cannot be made is a clear error" "[ $? -ne 0 ] && grep -q \"cannot create the folder '$tmp/plainfile' for the log '$tmp/plainfile/x.csv'\" '$tmp/err'"
"$bin" sim scenarios/demo/straight_offset.yaml --log "$tmp/ok.csv" --summary "$tmp/plainfile/s.json" -q > "$tmp/out" 2> "$tmp/err"
check "sim: a summary folder that cannot be made fails before the run" "[ $? -ne 0 ] && grep -q 'for the summary' '$tmp/err' && [ ! -e '$tmp/ok.csv' ]"
# sim --log X.csv writes X.json beside it, as run does, and report finds it.
"$bin" sim scenarios/demo/square_trajectory.yaml --log "$tmp/comp/sq.csv" -q
check "sim --log writes the companion summary" "[ $? -eq 0 ] && grep -q '\"rms_cross_track_m\"' '$tmp/comp/sq.json'"
"$bin" report "$tmp/comp/sq.csv" -o "$tmp/comp/sq.html" > /dev/null 2> "$tmp/err"
check "report of a sim log shows its summary" "[ $? -eq 0 ] && grep -q 'sq.json' '$tmp/err' && grep -q 'rms_cross_track_m' '$tmp/comp/sq.html'"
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
# The recommendation lies inside the grid printed, and every row of the table too.
in_grid() {  # file
  awk '/grid: ω_n in \[/ {s = $0; sub(/.*ω_n in \[/, "", s); split(s, a, /[],]/); wlo = a[1]; whi = a[2];
                         s = $0; sub(/.*ζ in \[/, "", s); split(s, b, /[],]/); zlo = b[1]; zhi = b[2]; g = 1}
       /<- best|^  auto / {rows++}
       g && /^ +[0-9.]+ +[0-9.]+ +[0-9.]+ mm/ {if ($1 < wlo - 1e-3 || $1 > whi + 1e-3 || $2 < zlo - 1e-3 || $2 > zhi + 1e-3) bad = 1; n++}
       /^  bandwidth: / {w = $2} /^  damping: / {z = $2}
       END {exit !(g && n > 0 && !bad && w >= wlo - 1e-3 && w <= whi + 1e-3 && z >= zlo - 1e-3 && z <= zhi + 1e-3)}' "$1"
}
check "tune --search: the table and the answer are inside the printed grid" "in_grid '$tmp/search'"
# Above the design's binding bound (the ω_n marked binding), the answer says so.
check "tune --search: an answer above the binding bound is explained" "awk '/<- binding/ {for (i = 1; i <= NF; i++) if (\$i == \"≤\") b = \$(i + 1)} /^  bandwidth: / {w = \$2} /^note: the best ω_n = .* is above the design.s binding bound/ {noted = 1} END {exit !(b > 0 && (w <= b + 1e-3 || noted))}' '$tmp/search'"
# The chapter's robot: the best is on the grid's edge, where the refinement would step out.
"$bin" tune --scenario scenarios/demo/straight_offset.yaml --search --set duration=6 > "$tmp/search2" 2>&1
check "tune --search: a best on the grid's edge stays inside the printed grid" "[ $? -eq 0 ] && grep -q 'grid: ω_n in \[0.6, 1.8\] rad/s' '$tmp/search2' && in_grid '$tmp/search2'"
check "tune --search: the answer above the binding bound is explained" "grep -q '^note: the best ω_n = .* rad/s is above the design.s binding bound, ω_n ≤ 1.2 rad/s (inner loop: ' '$tmp/search2'"
check "tune prints no labels of internal documents" "! grep -q '(P[0-9]*)\\|docs/math.md\\|§' '$tmp/tune' '$tmp/tune2' '$tmp/search' '$tmp/search2'"
"$bin" run --duration 3 --listen 127.0.0.1:0 --no-http --log "$tmp/run.csv" --summary "$tmp/run.json" -q > "$tmp/runout" 2> "$tmp/runerr"
check "run --duration 3 exits 0" "[ $? -eq 0 ]"
check "run prints the timing table" "grep -q 'control ' '$tmp/runout' && grep -q 'wake min' '$tmp/runout'"
check "run's log has a row per control period (52 ms: about 57 in 3 s)" "[ \$((\$(wc -l < '$tmp/run.csv') - 1)) -ge 50 ] && [ \$((\$(wc -l < '$tmp/run.csv') - 1)) -le 60 ]"
check "run's log rows are one period apart, but for counted overruns" "awk -F, 'NR > 2 && \$1 - prev > 0.078 {gaps++} NR > 1 {prev = \$1} END {print gaps + 0}' '$tmp/run.csv' | { read g; o=\$(grep -A2 '\"control\"' '$tmp/run.json' | grep -o '\"overruns\": [0-9]*' | grep -o '[0-9]*\$'); [ \"\$g\" -le \"\${o:-0}\" ]; }"
check "run's summary has per-task timing" "grep -q '\"wake_latency\"' '$tmp/run.json' && grep -q '\"script\"' '$tmp/run.json'"
"$bin" run --duration 0.5 --no-listen --no-http --log "$tmp/runs/companion.csv" -q > /dev/null 2>&1
check "run makes the log's folder and writes its companion JSON" "[ -s '$tmp/runs/companion.csv' ] && [ -s '$tmp/runs/companion.json' ] && grep -q '\"timing\"' '$tmp/runs/companion.json'"
"$bin" run --duration 0.2 --no-listen --http 127.0.0.1:0 --web-root /nonexistent/page -q > "$tmp/out" 2> "$tmp/err"
check "run --web-root of a missing directory is an error naming it" "[ $? -ne 0 ] && grep -q \"web-root '/nonexistent/page': no such directory\" '$tmp/err'"
mkdir -p "$tmp/emptyroot"
"$bin" run --duration 0.2 --no-listen --http 127.0.0.1:0 --web-root "$tmp/emptyroot" -q > "$tmp/out" 2> "$tmp/err"
check "run --web-root without index.html is an error naming it" "[ $? -ne 0 ] && grep -q \"web-root '$tmp/emptyroot': the directory has no index.html\" '$tmp/err'"
"$bin" replay "$tmp/log.csv" --http 127.0.0.1:0 --duration 0.2 --web-root "$tmp/emptyroot" > "$tmp/out" 2> "$tmp/err"
check "replay --web-root is checked too" "[ $? -ne 0 ] && grep -q 'has no index.html' '$tmp/err'"
printf '<html></html>\n' > "$tmp/emptyroot/index.html"
"$bin" run --duration 0.2 --no-listen --http 127.0.0.1:0 --web-root "$tmp/emptyroot" -q > "$tmp/out" 2> "$tmp/err"
check "run --web-root of a directory with index.html runs" "[ $? -eq 0 ]"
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
"$bin" send --to "127.0.0.1:$port" status extra > "$tmp/bad" 2>&1
check "send: an extra argument says what the command takes" "[ $? -eq 1 ] && grep -qx \"diffctl send: status takes no arguments (got 'extra')\" '$tmp/bad'"
"$bin" send --to "127.0.0.1:$port" set-point 1 > "$tmp/bad" 2>&1
check "send: a missing argument shows the usage" "[ $? -eq 1 ] && grep -qx 'diffctl send: set-point: expected X Y \[H\] (got 1 argument; usage: set-point X Y \[H\])' '$tmp/bad'"
"$bin" send --help > "$tmp/sendhelp" 2>&1
check "send --help lists each command's arguments and meaning once" "grep -q 'set-point X Y \[H\]  *target \[m, m, rad\]' '$tmp/sendhelp' && grep -q '^  status  *pose, mode' '$tmp/sendhelp' && grep -q -- '--hold' '$tmp/sendhelp' && grep -q -- '--repeat' '$tmp/sendhelp'"

kill -INT "$srv"; wait "$srv"
check "run stops on SIGINT with exit 0" "[ $? -eq 0 ]"
# set-point and set-velocity queued; a set-velocity still queued when the halt came is dropped.
check "run's summary counts the clients' commands" "awk '/\"commands_from_server\"|\"commands_discarded_by_halt\"/ {gsub(/,/, \"\"); n += \$2} END {exit n != 2}' '$tmp/srv.json'"
"$bin" send --to 127.0.0.1:1 status > "$tmp/bad" 2>&1
check "send: no server exits 2 and says so" "[ $? -eq 2 ] && grep -q 'cannot connect to 127.0.0.1:1' '$tmp/bad' && grep -q 'is .diffctl run. running there' '$tmp/bad'"
# A host without a port means the default port 7070 (127.0.0.2: nobody's run listens there).
"$bin" send --to 127.0.0.2 --timeout 2 status > "$tmp/bad" 2>&1
check "send --to HOST is HOST:7070" "[ $? -eq 2 ] && grep -q 'cannot connect to 127.0.0.2:7070' '$tmp/bad'"
"$bin" send --to 127.0.0.1: status > "$tmp/bad" 2>&1
check "send --to HOST: without the port is an error" "[ $? -eq 1 ] && grep -q 'the port is missing' '$tmp/bad'"
"$bin" send --to 127.0.0.1:0 status > "$tmp/bad" 2>&1
check "send --to port 0 is an error" "[ $? -eq 1 ] && grep -q 'the port must be a number from 1 to 65535' '$tmp/bad'"
"$bin" run --duration 1 --listen 0.0.0.0:0 --no-http -q > "$tmp/out" 2>&1
check "run off loopback without a token is refused, without a hint of another run" "[ $? -ne 0 ] && grep -q 'needs --token' '$tmp/out' && ! grep -q 'another diffctl run' '$tmp/out'"
# A second server: a token, a busy port, and velocity commands renewed by --hold and --repeat.
printf 's3cret\n' > "$tmp/token"
chmod 600 "$tmp/token"
"$bin" run --duration 20 --listen 127.0.0.1:0 --no-http --token-file "$tmp/token" -q > "$tmp/srv2out" 2> "$tmp/srv2err" &
srv2=$!
port2=""
for _ in $(seq 100); do
  port2=$(grep -o 'commands on 127.0.0.1:[0-9]*' "$tmp/srv2err" | grep -o '[0-9]*$' || true)
  [ -n "$port2" ] && "$bin" send --to "127.0.0.1:$port2" --token-file "$tmp/token" status > /dev/null 2>&1 && break
  sleep 0.05
done
check "the second server listens" "[ -n '$port2' ]"
"$bin" send --to "127.0.0.1:$port2" --token wrong status > "$tmp/bad" 2>&1
check "send: a wrong token is said, without the hint of no server" "[ $? -ne 0 ] && grep -q 'refused the token' '$tmp/bad' && ! grep -q 'running there' '$tmp/bad'"
"$bin" run --duration 1 --listen "127.0.0.1:$port2" --no-http -q > "$tmp/out" 2>&1
check "run on a busy port suggests another run" "[ $? -ne 0 ] && grep -q 'in use' '$tmp/out' && grep -q 'another diffctl run' '$tmp/out'"
send2() { "$bin" send --to "127.0.0.1:$port2" --token-file "$tmp/token" "$@"; }
# The status is the control task's snapshot: wait (at most 5 s) until it shows PATTERN.
wait_status() {  # pattern
  for _ in $(seq 100); do
    send2 status > "$tmp/st" 2>&1 && grep -q "$1" "$tmp/st" && return 0
    sleep 0.05
  done
  return 1
}
for args in "set-point -1 -0.5" "set-point -- -1 -0.5" "set-point -- 0.25 -1e-1 -0.5"; do
  send2 $args > "$tmp/neg" 2>&1
  check "send $args: negative numbers are numbers" "[ $? -eq 0 ] && grep -qx 'ok' '$tmp/neg'"
done
send2 set-point -- -1 -0.5 > /dev/null 2>&1
check "send set-point -- -1 -0.5 targets (-1, -0.5)" "wait_status 'x -1.0000 y -0.5000'"
send2 halt > /dev/null 2>&1
check "halt is in force" "wait_status 'mode halted (halt command)'"
"$bin" send --to ":$port2" --token-file "$tmp/token" status > "$tmp/st" 2>&1
check "send --to :PORT is this machine" "[ $? -eq 0 ] && grep -q '^estimate' '$tmp/st'"
watchdog_stops() { send2 status | grep -o '[0-9]* watchdog stops' | grep -o '^[0-9]*'; }
w0=$(watchdog_stops)
send2 --hold 1.3 set-velocity 0.05 0 > "$tmp/hold" 2>&1
check "send --hold 1.3 renews the velocity (over twice the watchdog's 0.5 s) and halts" "[ $? -eq 0 ] && grep -q '^ok: renewed [5-7] times in 1.[3-9] s, then halted' '$tmp/hold'"
check "after --hold: halted by the halt, no watchdog stop" "wait_status 'mode halted (halt command)' && [ \"\$(watchdog_stops)\" = '$w0' ]"
"$bin" send --to "127.0.0.1:$port2" --token-file "$tmp/token" --repeat set-angular-velocity 0.2 > "$tmp/rep" 2>&1 &
rep=$!
moving=""
wait_status '^t .*mode angular_velocity' && moving=1
kill -INT "$rep"; wait "$rep"
check "send --repeat: Ctrl-C halts and exits 0" "[ $? -eq 0 ] && [ -n '$moving' ] && grep -q 'then halted' '$tmp/rep' && grep -q 'interrupted' '$tmp/rep'"
check "after --repeat: halted by the halt, no watchdog stop" "wait_status 'mode halted (halt command)' && [ \"\$(watchdog_stops)\" = '$w0' ]"
send2 --hold 0.6 --every 0.1 set-velocity 0.05 0 > "$tmp/hold" 2>&1
check "send --hold 0.6 --every 0.1 renews ten times a second" "[ $? -eq 0 ] && grep -q '^ok: renewed [5-6] times in 0.[6-9] s, then halted' '$tmp/hold'"
send2 --hold 1 set-point 0 0 > "$tmp/bad" 2>&1
check "send --hold of a position command is refused" "[ $? -eq 1 ] && grep -q 'hold by themselves' '$tmp/bad'"
kill -INT "$srv2"; wait "$srv2"
check "the second server stops on SIGINT" "[ $? -eq 0 ]"
# Input size: a scenario over 16 MiB is refused at once, naming the file and the limit.
yes '# a comment line of a very large scenario file, to make it larger than the limit' | head -c 17000000 > "$tmp/huge.yaml"
timeout 10 "$bin" check "$tmp/huge.yaml" > "$tmp/out" 2> "$tmp/err"
check "check of a 17 MB scenario is refused by its size" "[ $? -eq 1 ] && grep -q \"huge.yaml: the scenario file is 16.2 MiB; at most 16 MiB allowed\" '$tmp/err'"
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
