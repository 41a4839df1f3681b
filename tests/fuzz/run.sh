#!/usr/bin/env bash
# Runs every libFuzzer target for FUZZ_SECONDS (default 600) on a writable copy of its seed
# corpus, FUZZ_JOBS targets at a time (default 2), and reports per target the executions
# libFuzzer did (stat::number_of_executed_units) and whether it found anything; the last line is
# one JSON object. Exits non-zero if any target found a crash, a timeout, an OOM or a leak.
# Used by `make fuzz`; the build directory (default build-fuzz) must hold the built targets.
#
#   tests/fuzz/run.sh [target ...]        FUZZ_SECONDS=30 FUZZ_JOBS=2 FUZZ_BUILD_DIR=build-fuzz FUZZ_EXTRA_ARGS=
set -uo pipefail
cd "$(dirname "$0")/../.."

SECONDS_PER_TARGET=${FUZZ_SECONDS:-600}
JOBS=${FUZZ_JOBS:-2}
BUILD=${FUZZ_BUILD_DIR:-build-fuzz}
SRC=tests/fuzz
ALL=(http_request json_body ws_message audio_reader scenario_file study_definition)
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=("${ALL[@]}")

# Per target: the largest input (ws_message and http_request reach past the 64 KiB message and
# header limits), the dictionary, and extra libFuzzer flags.
max_len() {
  case $1 in
    http_request) echo 131072 ;;
    ws_message) echo 72000 ;;
    *) echo 65536 ;;
  esac
}
dict() {
  case $1 in
    http_request) echo "$SRC/dict/http.dict" ;;
    audio_reader) echo "" ;;
    *) echo "$SRC/dict/json.dict" ;;
  esac
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:symbolize=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/$SRC/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
if [ -z "${ASAN_SYMBOLIZER_PATH:-}" ]; then
  for s in /usr/bin/llvm-symbolizer /usr/bin/llvm-symbolizer-14; do
    if [ -x "$s" ]; then export ASAN_SYMBOLIZER_PATH=$s; break; fi
  done
fi

run_one() {
  local t=$1 work="$BUILD/work/$1"
  local bin="$BUILD/${t}_fuzzer"
  mkdir -p "$work/corpus" "$work/artifacts"
  rm -f "$work"/artifacts/*
  # The committed seeds are copied, never written: new inputs go to the scratch corpus. Past
  # findings (findings/<target>-*) join them, so a fixed bug that comes back is found at once.
  cp -n "$SRC/corpus/$t"/* "$work/corpus/" 2>/dev/null || true
  for f in "$SRC/findings/$t"-*; do
    case $f in
      *.gz) zcat "$f" > "$work/corpus/$(basename "$f" .gz)" ;;  # reproducers that must be large
      *) [ -f "$f" ] && cp -n "$f" "$work/corpus/" ;;
    esac
  done
  local d; d=$(dict "$t")
  local args=(-max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 -max_len="$(max_len "$t")"
              -print_final_stats=1 -artifact_prefix="$work/artifacts/")
  [ -n "$d" ] && args+=(-dict="$d")
  # The server targets' I/O threads make the coverage of each input noisy and large, which is
  # where the entropic schedule spent a third of the time (measured: 45% more executions
  # without it). Leak detection stays on everywhere (in the server targets it costs a third of
  # the executions; -detect_leaks=0 would turn LeakSanitizer off altogether, even at exit).
  case $t in http_request|ws_message) args+=(-entropic=0) ;; esac
  # FUZZ_EXTRA_ARGS: more libFuzzer flags for every target, e.g. "-detect_leaks=0" for long runs
  # of the server targets, where the per-input leak check costs a third of the executions.
  # shellcheck disable=SC2206
  [ -n "${FUZZ_EXTRA_ARGS:-}" ] && args+=($FUZZ_EXTRA_ARGS)
  local start end rc
  start=$(date +%s)
  STARTLE_FUZZ_TMP="$work" nice -n 10 "$bin" "${args[@]}" "$work/corpus" > "$work/log" 2>&1
  rc=$?
  end=$(date +%s)
  local runs; runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/log" | tail -1 | grep -o '[0-9]*$')
  local findings; findings=$(find "$work/artifacts" -type f | wc -l)
  if [ "$rc" != 0 ] && [ "$findings" = 0 ]; then findings=1; fi  # died without an artifact
  echo "${runs:-0} $((end - start)) $findings $rc" > "$work/result"
}

if [ ! -x "$BUILD/${TARGETS[0]}_fuzzer" ]; then
  echo "fuzz: $BUILD/${TARGETS[0]}_fuzzer missing (build first: make fuzz)" >&2
  exit 2
fi
echo "fuzz: ${#TARGETS[@]} targets, ${SECONDS_PER_TARGET} s each, $JOBS at a time"
pids=()
for t in "${TARGETS[@]}"; do
  rm -f "$BUILD/work/$t/result"
  run_one "$t" &
  pids+=($!)
  while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n; done
done
wait

status=0
json='{"targets": {'
sep=""
for t in "${TARGETS[@]}"; do
  read -r runs secs findings rc < "$BUILD/work/$t/result" || { runs=0; secs=0; findings=1; rc=99; }
  if [ "$findings" != 0 ]; then
    status=1
    printf 'fuzz: %-17s %10s runs in %4s s  FOUND %s (exit %s): %s\n' "$t" "$runs" "$secs" "$findings" "$rc" \
      "$(ls "$BUILD/work/$t/artifacts" 2>/dev/null | tr '\n' ' ')"
    grep -m1 -E '^==[0-9]+==ERROR|==FUZZ FINDING==|^SUMMARY|runtime error|deadly signal|uncaught exception|terminate called' \
      "$BUILD/work/$t/log" | sed 's/^/      /'
    echo "      log: $BUILD/work/$t/log"
  else
    printf 'fuzz: %-17s %10s runs in %4s s  no findings\n' "$t" "$runs" "$secs"
  fi
  json+="$sep\"$t\": {\"runs\": $runs, \"seconds\": $secs, \"findings\": $findings}"
  sep=", "
done
json+='}}'
echo "$json"
exit $status
