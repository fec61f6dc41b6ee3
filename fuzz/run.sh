#!/usr/bin/env bash
# fuzz/run.sh [SECONDS]: builds the libFuzzer targets (CMake preset `fuzz`,
# clang++ with ASan + UBSan into build-fuzz/) and runs each for SECONDS
# (default 20) on a copy of its seed corpus in a temporary directory (the
# repository's fuzz/corpus/ never grows). One summary line a target; exits
# non-zero on any crash, timeout, leak or sanitizer report, keeping the
# reproducer and the log in build-fuzz/findings/. ASan's quarantine is held
# at 64 MB (ASAN_OPTIONS overrides) so that long runs stay far below the RSS
# limit; UBSan stops at its first report.
#   fuzz/run.sh 60
#   build-fuzz/bin/diffctl_codec_fuzz build-fuzz/findings/codec-crash-...   # replay one
set -euo pipefail

seconds=${1:-20}
if ! [[ $seconds =~ ^[0-9]+$ ]] || ((seconds < 1)); then
  echo "usage: fuzz/run.sh [SECONDS]   (SECONDS a positive integer, default 20)" >&2
  exit 2
fi
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

if [[ ! -f build-fuzz/CMakeCache.txt ]]; then
  cmake --preset fuzz >/dev/null || {
    echo "fuzz: cmake --preset fuzz failed (it needs clang++ and libclang-rt-14-dev)" >&2
    exit 1
  }
fi
work=$(mktemp -d "${TMPDIR:-/tmp}/diffctl-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT
if ! cmake --build --preset fuzz -j2 >"$work/build.log" 2>&1; then
  tail -40 "$work/build.log" >&2
  echo "fuzz: the build failed: cmake --build --preset fuzz" >&2
  exit 1
fi
findings=build-fuzz/findings
status=0

for target in codec loader board ssl_vision udp_pose; do
  corpus=$work/corpus-$target
  cp -r "fuzz/corpus/$target" "$corpus"
  seeds=$(find "$corpus" -type f | wc -l)
  log=$work/$target.log
  max_len=4096
  if [[ $target == codec ]]; then max_len=9000; fi  # past the 4096-byte line limit
  rc=0
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:quarantine_size_mb=64} \
  UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1} \
    "build-fuzz/bin/diffctl_${target}_fuzz" \
      -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len="$max_len" \
      -dict="fuzz/$target.dict" -print_final_stats=1 \
      -artifact_prefix="$work/$target-" "$corpus" >"$log" 2>&1 || rc=$?

  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)
  cov=$(grep -Eo 'cov: [0-9]+' "$log" | tail -1 | cut -d' ' -f2 || true)
  files=$(find "$corpus" -type f | wc -l)
  # A UBSan report that did not stop the run is a finding too.
  if ((rc != 0)) || grep -qE 'runtime error:|ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)' "$log"; then
    status=1
    mkdir -p "$findings"
    cp "$log" "$findings/$target.log"
    for artifact in "$work/$target-"*; do
      if [[ -e $artifact ]]; then cp "$artifact" "$findings/"; fi
    done
    echo "fuzz $target: FAILED (exit $rc) after ${execs:-?} runs in ${seconds}s; log and reproducer in $findings/:"
    grep -E 'ERROR:|runtime error:|SUMMARY:|invariant violated|Test unit written' "$log" | head -8 | sed 's/^/  /' || true
  else
    echo "fuzz $target: ok, ${execs:-?} runs in ${seconds}s, coverage ${cov:-?}," \
         "corpus $seeds -> $files inputs, peak RSS ${rss:-?} MB"
  fi
done
exit $status
