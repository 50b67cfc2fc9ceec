#!/usr/bin/env bash
# Builds the test suite with AddressSanitizer + UndefinedBehaviorSanitizer in
# build-asan/ (its own folder: nothing is shared with build/) and runs it (CTest).
# Installs what is missing first, as scripts/build.sh does. Any sanitizer report
# fails its test. What runs by default and how long it takes: docs/sanitizers.md.
# Usage: scripts/sanitize.sh [ctest options]   (none: the default set, -L unit)
#   e.g. scripts/sanitize.sh -L ml -LE slow    or    scripts/sanitize.sh -R Poisson
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/setup.sh"
build="${TRJ_ASAN_BUILD_DIR:-$here/build-asan}"
jobs="${TRJ_JOBS:-$(nproc)}"
if [ ! -f "$build/build.ninja" ]; then
  # -O1 -g1: line tables are all a stack trace needs, and a third cheaper to
  # compile than -g; -O1 keeps the traces close to the source.
  cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DTRJ_SANITIZE=ON -DTRJ_BUILD_TESTS=ON -DTRJ_BUILD_BENCHMARKS=OFF >/dev/null
fi

[ $# -eq 0 ] && set -- -L unit
# Build what the chosen tests need: the unit tests need only trj_base, so the
# default set skips compiling anything against LibTorch.
targets=(all)
case " $* " in
  *" -L unit "*|*" -Lunit "*|*" --label-regex unit "*) targets=(trj_unit_tests) ;;
esac
cmake --build "$build" -j "$jobs" --target "${targets[@]}"

supp="$here/tests/sanitizer"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:print_stacktrace=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:suppressions=$supp/asan.supp"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$supp/ubsan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
cd "$build"
ctest --output-on-failure -j "$jobs" "$@"
