#!/usr/bin/env bash
# README command 2: install, build, and run every test (unit and integration) with CTest.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CRANE_BUILD_DIR:-$root/build}"
bash "$root/deploy/build.sh" -DCRANE_WERROR=ON  # warnings fail the build here (CI, developers)
echo "run-tests: install and build ${SECONDS} s (ctest prints its own total)"
cd "$build"
ctest --output-on-failure --timeout 300 -j "$(nproc)" "$@"
