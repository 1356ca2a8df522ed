#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) into build-fuzz/ and runs each for a
# bounded time from its seed corpus:
#   fuzz_plant_config, fuzz_job,                CRANE_FUZZ_SECONDS each (default 60), seeds in
#   fuzz_store_records                          tests/fuzz/corpus/<target>
#   fuzz_topic_<Type>, one per DDS topic type   CRANE_TOPIC_FUZZ_SECONDS each (default 20), seeds
#                                               written by fuzz_topic_seeds into build-fuzz/seeds
# The topic fuzzers need the IDL library, so this is a DDS build (fastddsgen, Fast DDS).
# A crash, a sanitizer report or a hang (> 10 s for one input) fails the run; the input that
# caused it is left in build-fuzz/findings/<target>/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CRANE_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds="${CRANE_FUZZ_SECONDS:-60}"
topic_seconds="${CRANE_TOPIC_FUZZ_SECONDS:-20}"
topics=(JobRequest JobStatus StopCommand ResetCommand PlanRequest Plan Telemetry ActuatorCommand ControllerStatus
        PlannerStatus DispatcherStatus)
bash "$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCRANE_BUILD_DDS=ON -DCRANE_BUILD_BENCH=OFF -DCRANE_FUZZ=ON \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -fsanitize=fuzzer-no-link"
targets=(fuzz_plant_config fuzz_job fuzz_store_records fuzz_topic_seeds)
for topic in "${topics[@]}"; do targets+=("fuzz_topic_$topic"); done
cmake --build "$build" --parallel "$(nproc)" --target "${targets[@]}"

# run NAME SECONDS CORPUS...: one bounded libFuzzer run, its stats on success, the log tail on failure.
run() {
  local name="$1" time="$2"
  shift 2
  local work="$build/corpus/$name" findings="$build/findings/$name"
  mkdir -p "$work" "$findings"
  echo "== $name for ${time} s"
  "$build/tests/fuzz/$name" -max_total_time="$time" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$work" "$@" \
    2>"$build/$name.log" || { tail -n 60 "$build/$name.log"; exit 1; }
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$build/$name.log"
}

for target in plant_config job store_records; do
  run "fuzz_$target" "$seconds" "$root/tests/fuzz/corpus/$target"
done
rm -rf "$build/seeds"
"$build/tests/fuzz/fuzz_topic_seeds" "$build/seeds"
for topic in "${topics[@]}"; do
  run "fuzz_topic_$topic" "$topic_seconds" "$build/seeds/$topic"
done
