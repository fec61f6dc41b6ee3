#!/usr/bin/env bash
# Command latency of `diffctl run` (docs/protocol.md): from a command's arrival at the
# server to the duty written by the control cycle that applied it, with the
# simulated robot in real time. Sends N set_point commands 10–99 ms apart
# (uncorrelated with the 52 ms control grid) with `diffctl send`, then prints
# the distribution from the run's summary. Target: <= one control period + 1 ms.
# With JSON, also writes {"sent": N, "failed": F, "run": <the run's summary>} to
# that file (tools/bench_results.py reads it).
#   usage: tools/command_latency.sh [BIN] [N] [PORT] [JSON]
set -euo pipefail
bin=${1:-build/bin/diffctl}
n=${2:-100}
port=${3:-7079}
json=${4:-}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$bin" run --listen "127.0.0.1:$port" --no-http --duration $((n / 8 + 4)) -q --summary "$out/run.json" \
  > "$out/run.txt" 2> "$out/err.txt" &
pid=$!
for _ in $(seq 100); do  # until it answers
  "$bin" send --to "127.0.0.1:$port" status > /dev/null 2>&1 && break
  sleep 0.05
done
failed=0
for i in $(seq "$n"); do
  x=$(awk -v i="$i" 'BEGIN { printf "%.3f", (i % 20) * 0.01 }')
  "$bin" send --to "127.0.0.1:$port" set-point "$x" 0 > /dev/null 2>&1 || failed=$((failed + 1))
  sleep "0.0$((RANDOM % 90 + 10))"
done
wait "$pid"
echo "  sent $n set_point commands ($failed failed)"
grep -A6 '"command_latency_us"' "$out/run.json" | tr -d ' ,"' | grep -E '^(min|mean|p99|p999|max|count):' |
  tr '\n' ' ' | sed 's/^/  command latency [µs]: /; s/$/\n/'
grep -A4 '"control": {' "$out/run.json" | tr -d ' ,"' | grep -E '^(activations|overruns|skipped):' |
  tr '\n' ' ' | sed 's/^/  control task: /; s/$/\n/'
grep -A3 '"control": {' "$out/run.json" > /dev/null
grep 'command to motors' "$out/run.txt" | sed 's/^/  /'
if [ -n "$json" ]; then
  { printf '{"sent": %d, "failed": %d, "run": ' "$n" "$failed"; cat "$out/run.json"; echo '}'; } > "$json"
fi
