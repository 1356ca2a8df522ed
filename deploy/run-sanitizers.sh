#!/usr/bin/env bash
# Builds the whole project with clang under AddressSanitizer + UndefinedBehaviorSanitizer into
# build-asan/ and runs every unit and integration test there. Any sanitizer report fails the run.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CRANE_ASAN_BUILD_DIR:-$root/build-asan}"
bash "$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCRANE_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake --build "$build" --parallel "$(nproc)"
cd "$build"
# new_delete_type_mismatch=0: Fast DDS 2.9 itself (uninstrumented, Debian's build) deletes its
# StatisticsReaderImpl through a base pointer of another size; nothing of ours is involved.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:new_delete_type_mismatch=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# One test at a time: instrumented services run several times slower, and the real-time loops
# (1 kHz control, 500 Hz telemetry) of two tests at once overload two cores.
ctest --output-on-failure --timeout 300 -j 1 -LE deploy "$@"
