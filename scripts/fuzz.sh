#!/usr/bin/env bash
# Builds the libFuzzer harnesses of every reader (fuzz/, docs/fuzzing.md) with clang,
# AddressSanitizer and UndefinedBehaviorSanitizer in build-fuzz/ (its own folder),
# seeds their corpora from the tests' generators and tests/data/fuzz/, and runs each
# harness for the given time. Prints per harness: executions, executions/s, coverage
# (libFuzzer's final cov and ft), corpus size and crashes; exits 1 if any harness
# crashed, leaked, hung or ran out of memory (the input is in
# build-fuzz/artifacts/<reader>/, its report in build-fuzz/logs/<reader>.log).
# Usage: scripts/fuzz.sh [seconds per harness, default 60] [harness names...]
#   e.g. scripts/fuzz.sh 600            (the acceptance run: 10 minutes each)
#        scripts/fuzz.sh 30 bvh obj
# TRJ_FUZZ_BUILD_DIR overrides build-fuzz/; TRJ_FUZZ_RSS_MB (2048) and
# TRJ_FUZZ_TIMEOUT (10 s per input) set libFuzzer's limits.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
[ $# -gt 0 ] && shift
bash "$here/scripts/setup.sh" clang-14 libclang-rt-14-dev lld-14
build="${TRJ_FUZZ_BUILD_DIR:-$here/build-fuzz}"
jobs="${TRJ_JOBS:-$(nproc)}"
if [ ! -f "$build/build.ninja" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DTRJ_BUILD_FUZZERS=ON -DTRJ_BUILD_TESTS=OFF -DTRJ_BUILD_BENCHMARKS=OFF >/dev/null
fi
# The checkpoint harnesses compile trj's networks against LibTorch (a few minutes
# the first time); TRJ_FUZZ_CHECKPOINT=0 leaves them out.
targets=(trj_fuzzers)
[ "${TRJ_FUZZ_CHECKPOINT:-1}" = 0 ] || targets+=(trj_fuzzers_checkpoint)
cmake --build "$build" -j "$jobs" --target "${targets[@]}"

# Seeds: the generators (seed-* files, rewritten each run) beside what earlier runs
# found; tests/data/fuzz/<reader>/ (the kept crash inputs) is read as a second corpus.
bvh_sample="$here/../shared/data/motions/cmu_131_03.bvh"
[ -f "$bvh_sample" ] || bvh_sample=""
"$build/fuzz/trj_fuzz_make_corpus" "$build/corpus" $bvh_sample >/dev/null
[ ! -x "$build/fuzz/trj_fuzz_make_checkpoint_corpus" ] || "$build/fuzz/trj_fuzz_make_checkpoint_corpus" "$build/corpus" >/dev/null

if [ $# -gt 0 ]; then
  harnesses=("$@")
else
  harnesses=()
  for f in "$build"/fuzz/fuzz_*; do [ -x "$f" ] && harnesses+=("$(basename "$f" | sed 's/^fuzz_//')"); done
fi

scratch="/dev/shm/trj-fuzz-run-$$"
[ -d /dev/shm ] || scratch="${TMPDIR:-/tmp}/trj-fuzz-run-$$"
mkdir -p "$scratch" "$build/logs"
trap 'rm -rf "$scratch"' EXIT
export TRJ_FUZZ_TMP="$scratch"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:print_stacktrace=1:detect_stack_use_after_return=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
# Leaks inside Debian's LibTorch on malformed archives (fuzz/lsan.supp says which).
export LSAN_OPTIONS="suppressions=$here/fuzz/lsan.supp:print_suppressions=0"

printf '%-11s %7s %11s %8s %6s %7s %7s  %s\n' harness seconds executions "exec/s" cov ft corpus result
failed=0
for h in "${harnesses[@]}"; do
  bin="$build/fuzz/fuzz_$h"
  [ -x "$bin" ] || { echo "fuzz.sh: no harness fuzz_$h in $build/fuzz" >&2; exit 2; }
  corpus="$build/corpus/$h"
  artifacts="$build/artifacts/$h"
  log="$build/logs/$h.log"
  mkdir -p "$corpus" "$artifacts"
  dirs=("$corpus")
  [ -d "$here/tests/data/fuzz/$h" ] && dirs+=("$here/tests/data/fuzz/$h")
  case "$h" in
    config|dataset|joint_map) dict=json ;;
    npz|body_model|dmpl|amass) dict=npy ;;
    *) dict="$h" ;;
  esac
  opts=()
  [ -f "$here/fuzz/dicts/$dict.dict" ] && opts+=(-dict="$here/fuzz/dicts/$dict.dict")
  before=$(find "$artifacts" -type f | wc -l)
  start=$(date +%s)
  rc=0
  "$bin" -max_total_time="$seconds" -rss_limit_mb="${TRJ_FUZZ_RSS_MB:-2048}" -timeout="${TRJ_FUZZ_TIMEOUT:-10}" \
    -print_final_stats=1 -artifact_prefix="$artifacts/" "${opts[@]}" "${dirs[@]}" >"$log" 2>&1 || rc=$?
  took=$(( $(date +%s) - start ))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  units=$(find "$corpus" -type f | wc -l)
  new=$(( $(find "$artifacts" -type f | wc -l) - before ))
  if [ "$rc" -eq 0 ] && [ "$new" -eq 0 ]; then
    result="ok, 0 crashes"
  else
    failed=1
    artifact=$(ls -t "$artifacts" 2>/dev/null | head -1)
    kind=$(grep -m1 -o 'ERROR: [A-Za-z]*Sanitizer: [a-z-]*\|ERROR: libFuzzer: [a-z-]*\|runtime error: .*\|terminate called.*' "$log" || true)
    result="FAILED (exit $rc): ${kind:-see log}; input $artifacts/$artifact; log $log"
  fi
  printf '%-11s %7s %11s %8s %6s %7s %7s  %s\n' "$h" "$took" "${execs:--}" "${rate:--}" "${cov:--}" "${ft:--}" "$units" "$result"
done
exit "$failed"
