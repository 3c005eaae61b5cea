#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (clang, ASan + UBSan + LSan) in build-fuzz/ and runs each
# for SECONDS seconds on a working copy of its seed corpus. Any crash, sanitizer report, leak,
# hang (> 5 s on one input), memory blow-up (> 2 GB) or violated invariant is a finding: the
# input is kept under build-fuzz/fuzz-work/<target>/ and the script exits non-zero.
set -euo pipefail

usage() {
  cat <<'EOF'
Usage: scripts/fuzz.sh [options] [SECONDS] [TARGET...]

Runs every fuzz target (or the TARGETs named, e.g. demo_hdf5_fuzz) for SECONDS seconds each
(default 60) and prints per target: executions, coverage and corpus growth, OK or FAILED.
Exits non-zero on any finding.

Options:
  --runs N    stop a target after N executions instead (SECONDS still caps it)
  --jobs N    run N targets at a time (default 1)
  --list      list the targets and exit
  --no-build  use build-fuzz/ as it is
  -h, --help  this text

Environment: AUTODIG_FUZZ_DIR (build folder, default build-fuzz), AUTODIG_JOBS (build jobs,
default 1), CC / CXX (default clang / clang++).

The seed corpora are fuzz/corpus/<target>/ (read only: libFuzzer writes the inputs it finds
into build-fuzz/fuzz-work/<target>/corpus/, which later runs start from). A finding is saved as
build-fuzz/fuzz-work/<target>/crash-*, leak-*, timeout-* or oom-*; reproduce it with
  build-fuzz/fuzz/<target> <file>
EOF
}

cd "$(dirname "$0")/.."
seconds=60
runs=0
jobs=1
build=1
list=0
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h | --help) usage; exit 0 ;;
    --runs) runs=$2; shift ;;
    --jobs) jobs=$2; shift ;;
    --list) list=1 ;;
    --no-build) build=0 ;;
    -*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *)
      if [[ "$1" =~ ^[0-9]+$ ]]; then seconds=$1; else targets+=("$1"); fi ;;
  esac
  shift
done

dir=${AUTODIG_FUZZ_DIR:-build-fuzz}
if [ "$build" = 1 ]; then
  if [ ! -f "$dir/CMakeCache.txt" ]; then
    # -O1 with assertions (no NDEBUG): fast enough, and an assert is a finding too. Tests and
    # libtorch's ACT network are not needed (the ACT checkpoint format is torch-free).
    cmake -S . -B "$dir" -DAUTODIG_FUZZ=ON -DAUTODIG_BUILD_TESTS=OFF -DAUTODIG_ACT=OFF \
      -DCMAKE_C_COMPILER="${CC:-clang}" -DCMAKE_CXX_COMPILER="${CXX:-clang++}" \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" >/dev/null
  fi
  cmake --build "$dir" -j "${AUTODIG_JOBS:-1}" --target autodig_fuzzers
fi
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets <"$dir/fuzz/targets.txt"
fi
if [ "$list" = 1 ]; then
  printf '%s\n' "${targets[@]}"
  exit 0
fi

work=$dir/fuzz-work
mkdir -p "$work"
# libhdf5 keeps some metadata-cache state after a failed checksum (as in scripts/test.sh).
supp=$PWD/scripts/lsan.supp
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$supp}

run_one() {
  local t=$1 bin=$dir/fuzz/$1 out=$work/$1
  mkdir -p "$out/corpus"
  rm -f "$out"/crash-* "$out"/leak-* "$out"/timeout-* "$out"/oom-* "$out"/slow-unit-*
  if [ -d "fuzz/corpus/$t" ]; then cp -n fuzz/corpus/"$t"/* "$out/corpus/" 2>/dev/null || true; fi
  local seeds
  seeds=$(find "$out/corpus" -type f | wc -l)
  local args=(-max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -detect_leaks=1
    -print_final_stats=1 -artifact_prefix="$out/" "$out/corpus")
  [ "$runs" -gt 0 ] && args=(-runs="$runs" "${args[@]}")
  local rc=0
  "$bin" "${args[@]}" >"$out/log.txt" 2>&1 || rc=$?
  local execs cov0 cov1 newu secs
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out/log.txt" | tail -1)
  newu=$(sed -n 's/^stat::new_units_added: *//p' "$out/log.txt" | tail -1)
  secs=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$out/log.txt" | tail -1)
  cov0=$(grep -m1 -o 'INITED cov: [0-9]*' "$out/log.txt" | grep -o '[0-9]*$' || true)
  cov1=$(grep -o 'cov: [0-9]*' "$out/log.txt" | tail -1 | grep -o '[0-9]*$' || true)
  local status=OK
  if [ "$rc" -ne 0 ] || compgen -G "$out/crash-*" >/dev/null || compgen -G "$out/leak-*" \
    >/dev/null || compgen -G "$out/timeout-*" >/dev/null || compgen -G "$out/oom-*" >/dev/null; then
    status=FAILED
  fi
  printf '%-26s %-6s %10s runs in %4ss (%s/s)  cov %s -> %s  +%s inputs (from %s)\n' "$t" \
    "$status" "${execs:-?}" "${secs:-?}" \
    "$([ -n "${execs:-}" ] && [ "${secs:-0}" -gt 0 ] && echo $((execs / secs)) || echo '?')" \
    "${cov0:-?}" "${cov1:-?}" "${newu:-?}" "$seeds"
  if [ "$status" = FAILED ]; then
    echo "  see $out/log.txt; inputs: $(ls "$out" | grep -E '^(crash|leak|timeout|oom)-' | tr '\n' ' ')"
    grep -m3 -E 'ERROR: |runtime error|fuzz invariant|Timeout|out-of-memory' "$out/log.txt" |
      sed 's/^/  /' || true
    return 1
  fi
}

echo "fuzzing ${#targets[@]} targets, ${seconds}s each$([ "$runs" -gt 0 ] && echo " or $runs runs")"
failed=0
if [ "$jobs" -le 1 ]; then
  for t in "${targets[@]}"; do run_one "$t" || failed=1; done
else
  export -f run_one
  export dir work seconds runs
  printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one "$@"' _ {} || failed=1
fi
if [ "$failed" = 1 ]; then
  echo "fuzz.sh: FAILED (findings above)" >&2
  exit 1
fi
echo "fuzz.sh: all targets OK"
