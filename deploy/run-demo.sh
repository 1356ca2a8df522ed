#!/usr/bin/env bash
# README command 1: install, build, and run the main job — the paper's experiment
# (0 → 0.6 m, 0.4 m cable, Vmax 0.3 m/s, α = 5) on the lab crane.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CRANE_BUILD_DIR:-$root/build}"
bash "$root/deploy/build.sh"
cranectl="$build/services/cranectl/cranectl"
config="$root/configs/lab-crane.yaml"
job=(--config "$config" --from 0 --to 0.6 --cable-start 0.4 --cable-travel 0.4 --vmax 0.3 --alpha 5)

echo "== plan (direct swing-constraint method, PSO + finish)"
"$cranectl" plan "${job[@]}"
echo "== offline closed loop: PD (kp 700, kd 200) on the simulated lab crane"
"$cranectl" simulate "${job[@]}" --controller pd
echo "== offline closed loop: PD + model feedforward"
"$cranectl" simulate "${job[@]}" --controller pd-ff
