#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) into build-fuzz/ and runs each for a
# bounded time (CRANE_FUZZ_SECONDS, default 60) from its seed corpus in tests/fuzz/corpus.
# A crash, a sanitizer report or a hang (> 10 s for one input) fails the run; the input that
# caused it is left in build-fuzz/findings/<target>/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CRANE_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds="${CRANE_FUZZ_SECONDS:-60}"
bash "$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCRANE_BUILD_DDS=OFF -DCRANE_BUILD_BENCH=OFF -DCRANE_FUZZ=ON \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -fsanitize=fuzzer-no-link"
cmake --build "$build" --parallel "$(nproc)" --target fuzz_plant_config fuzz_job fuzz_journal
for target in plant_config job journal; do
  work="$build/corpus/$target" findings="$build/findings/$target"
  mkdir -p "$work" "$findings"
  echo "== fuzz_$target for ${seconds} s"
  "$build/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$work" "$root/tests/fuzz/corpus/$target" \
    2>"$build/fuzz_$target.log" || { tail -n 60 "$build/fuzz_$target.log"; exit 1; }
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$build/fuzz_$target.log"
done
