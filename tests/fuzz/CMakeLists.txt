# libFuzzer targets (clang only): configure with -DCRANE_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++.
# Each target links the core built with the same sanitizers; seed corpora live in corpus/<target>.
# Run one for a bounded time:  build-fuzz/tests/fuzz/fuzz_plant_config -max_total_time=60 \
#                                  tests/fuzz/corpus/plant_config
foreach(target plant_config job journal)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE crane_common)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
