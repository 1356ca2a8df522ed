#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) into build-fuzz/ and runs each for a
# bounded time from its seed corpus:
#   fuzz_plant_config, fuzz_job,                CRANE_FUZZ_SECONDS each (default 20), seeds in
#   fuzz_store_records                          tests/fuzz/corpus/<target>
#   fuzz_topic_<Type>, one per DDS topic type   CRANE_TOPIC_FUZZ_SECONDS each (default 8), seeds
#                                               written by fuzz_topic_seeds into build-fuzz/seeds
# The defaults are CI's short runs: every target starts from its seeds and is fuzzed briefly.
#
#   deploy/run-fuzzers.sh            CI's run (20 s and 8 s; about 2.5 minutes of fuzzing)
#   deploy/run-fuzzers.sh --long     the long run, by hand or on a schedule: 60 s and 20 s per
#                                    target (what CI ran before; about 7 minutes of fuzzing).
#                                    For longer still set the two variables, e.g.
#                                    CRANE_FUZZ_SECONDS=600 CRANE_TOPIC_FUZZ_SECONDS=120
#                                    deploy/run-fuzzers.sh --long (the variables win over either).
# CRANE_FUZZ_JOBS targets run at once (default: the number of cores; libFuzzer uses one each).
# The fuzzers only deserialize and check samples: no DDS participant, nothing on the network.
# The topic fuzzers need the IDL library, so this is a DDS build (fastddsgen, Fast DDS).
# A crash, a sanitizer report or a hang (> 10 s for one input) fails the run; the input that
# caused it is left in build-fuzz/findings/<target>/. The corpus each run grows is kept in
# build-fuzz/corpus/<target>/ and is the next run's starting point in the same build tree.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CRANE_FUZZ_BUILD_DIR:-$root/build-fuzz}"
default_seconds=20 default_topic_seconds=8
case "${1:-}" in
  "") ;;
  --long) default_seconds=60 default_topic_seconds=20 ;;
  *) echo "usage: run-fuzzers.sh [--long]" >&2; exit 2 ;;
esac
seconds="${CRANE_FUZZ_SECONDS:-$default_seconds}"
topic_seconds="${CRANE_TOPIC_FUZZ_SECONDS:-$default_topic_seconds}"
jobs="${CRANE_FUZZ_JOBS:-$(nproc)}"
topics=(JobRequest JobStatus StopCommand ResetCommand LoadHandling PlanRequest Plan Telemetry ActuatorCommand ControllerStatus
        PlannerStatus DispatcherStatus)
bash "$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCRANE_BUILD_DDS=ON -DCRANE_BUILD_BENCH=OFF -DCRANE_FUZZ=ON \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -fsanitize=fuzzer-no-link"
targets=(fuzz_plant_config fuzz_job fuzz_store_records fuzz_topic_seeds)
for topic in "${topics[@]}"; do targets+=("fuzz_topic_$topic"); done
cmake --build "$build" --parallel "$(nproc)" --target "${targets[@]}"
echo "run-fuzzers: install and build ${SECONDS} s"
built_s=$SECONDS

# run NAME SECONDS CORPUS...: one bounded libFuzzer run; one line with its stats on success, the
# log tail on failure (status 1).
run() {
  local name="$1" time="$2"
  shift 2
  local work="$build/corpus/$name" findings="$build/findings/$name" start=$SECONDS
  mkdir -p "$work" "$findings"
  if ! "$build/tests/fuzz/$name" -max_total_time="$time" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$findings/" "$work" "$@" 2>"$build/$name.log"; then
    { echo "== $name FAILED after $((SECONDS - start)) s (log: $build/$name.log)"; tail -n 60 "$build/$name.log"; } >&2
    return 1
  fi
  echo "== $name ${time} s: $(grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$build/$name.log" |
    tr -s ' ' | tr '\n' ' ')"
}

rm -rf "$build/seeds"
"$build/tests/fuzz/fuzz_topic_seeds" "$build/seeds"
echo "fuzzing: ${seconds} s per target, ${topic_seconds} s per topic type, $jobs at once"
# $jobs lanes run at once, each its share of the targets one after the other (longest first, each
# to the lane with the least time so far). Every target runs even when one fails; the run fails at
# the end.
runs=()  # "NAME SECONDS CORPUS"
for target in plant_config job store_records; do runs+=("fuzz_$target $seconds $root/tests/fuzz/corpus/$target"); done
for topic in "${topics[@]}"; do runs+=("fuzz_topic_$topic $topic_seconds $build/seeds/$topic"); done
declare -a lane_time lane_runs
for ((l = 0; l < jobs; l++)); do lane_time[l]=0; lane_runs[l]=""; done
while read -r entry; do
  best=0
  for ((l = 1; l < jobs; l++)); do [ "${lane_time[l]}" -lt "${lane_time[best]}" ] && best=$l; done
  lane_time[best]=$((lane_time[best] + $(cut -d' ' -f2 <<<"$entry")))
  lane_runs[best]+="$entry"$'\n'
done < <(printf '%s\n' "${runs[@]}" | sort -k2,2nr -s)
pids=()
for ((l = 0; l < jobs; l++)); do
  [ -n "${lane_runs[l]}" ] || continue
  (
    status=0
    while read -r name time corpus; do
      [ -n "$name" ] || continue
      run "$name" "$time" "$corpus" || status=1
    done <<<"${lane_runs[l]}"
    exit "$status"
  ) &
  pids+=($!)
done
failed=0
for pid in "${pids[@]}"; do wait "$pid" || failed=1; done
if [ "$failed" -ne 0 ]; then
  echo "run-fuzzers: a fuzz target failed (see above; inputs in $build/findings/)" >&2
  exit 1
fi
echo "run-fuzzers: all ${#runs[@]} targets ran clean, fuzzing $((SECONDS - built_s)) s"
