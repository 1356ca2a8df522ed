#!/usr/bin/env bash
# Builds the whole project with clang under AddressSanitizer + UndefinedBehaviorSanitizer into
# build-asan/ and runs every unit and integration test there. Any sanitizer report fails the run.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CRANE_ASAN_BUILD_DIR:-$root/build-asan}"
bash "$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCRANE_BUILD_BENCH=OFF -DCRANE_WERROR=ON \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake --build "$build" --parallel "$(nproc)"
echo "run-sanitizers: install and build ${SECONDS} s (ctest prints its own total)"
cd "$build"
# new_delete_type_mismatch=0: Fast DDS 2.9 itself (uninstrumented, Debian's build) deletes its
# StatisticsReaderImpl through a base pointer of another size; nothing of ours is involved.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:new_delete_type_mismatch=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# One test at a time: instrumented services run several times slower, and the real-time loops
# (1 kHz control, 500 Hz telemetry) of two tests at once overload two cores.
# Not the secured_stack security tests either (tests/security): instrumented, Fast DDS's security
# code leaves the secured 1 kHz control loop so far behind that the controller loses the move (its
# commands exceed the force limit, the speed soft limit stops it at an end stop), and a cranectl
# holding another CA's certificate ends with LeakSanitizer reports of OpenSSL objects (about 20
# certificates' worth, seen only with a foreign CA's failed handshakes, so most likely Fast DDS
# 2.9.1's authentication; the uninstrumented stacks end in libcrypto). The security cases
# without a move (bad files, the mes identity's refusals, the network profile) run here.
ctest --output-on-failure --timeout 300 -j 1 -LE "deploy|secured_stack" "$@"
