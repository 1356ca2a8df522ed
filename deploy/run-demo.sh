#!/usr/bin/env bash
# README command 1: install what is missing, build, and run the main job — the whole stack
# (dispatcher, planner, controller, simulator) on loopback DDS doing the paper's experiment.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CRANE_BUILD_DIR:-$root/build}"
bash "$root/deploy/build.sh"
exec bash "$root/deploy/demo-job.sh" "$build"
