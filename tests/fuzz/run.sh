#!/usr/bin/env bash
# Runs every libFuzzer target of tests/fuzz for a bounded time and fails on any crash, leak,
# sanitizer report or timeout (docs/errors.md). Usage: tests/fuzz/run.sh BUILD_DIR SECONDS [JOBS]
# Each target starts from its seed corpus tests/fuzz/corpus/NAME (never modified: new inputs go
# to a scratch copy); a failing input is kept as BUILD_DIR/fuzz/NAME/crash-* and its log printed.
set -euo pipefail
build=${1:?build dir}
seconds=${2:-30}
jobs=${3:-2}
here=$(cd "$(dirname "$0")" && pwd)
work="$build/fuzz"
targets=(obj stl rig pose anatomy animation)
mkdir -p "$work"
run_one() {
  local name=$1 dir="$work/$1"
  rm -rf "$dir" && mkdir -p "$dir/corpus"
  # -rss_limit_mb and -malloc_limit_mb: an input that makes a reader allocate gigabytes is a bug.
  # TMPDIR: the target writes each input to a file (FuzzUtil.h); it stays in $dir, not in /tmp.
  if TMPDIR="$dir" "$build/tests/fuzz/fuzz_$name" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 \
       -malloc_limit_mb=1024 -max_len=65536 -print_final_stats=1 -artifact_prefix="$dir/" \
       "$dir/corpus" "$here/corpus/$name" >"$dir/log.txt" 2>&1; then
    echo "fuzz $name: ok, $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$dir/log.txt" |
      grep -o '[0-9]*$') inputs in ${seconds} s"
  else
    echo "fuzz $name: FAILED (log $dir/log.txt, input $(ls "$dir"/crash-* "$dir"/leak-* \
      "$dir"/timeout-* "$dir"/oom-* 2>/dev/null | head -1))"
    tail -n 40 "$dir/log.txt"
    return 1
  fi
}
failed=0
pids=()
for name in "${targets[@]}"; do
  run_one "$name" &
  pids+=($!)
  if [ ${#pids[@]} -ge "$jobs" ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || failed=1; done
exit $failed
