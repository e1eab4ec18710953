#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer run: the whole project built with gcc -fsanitize=address,undefined
# (-fno-sanitize-recover: any finding aborts its process) into build-san/, then the test suite and the README example
# (scripts/run_example.sh) on it. Prints the counts of findings; exit 0 only when both ran clean.
# About 15 min to build and 20 min to run on 2 cores. Third-party code is built without sanitizers (Debian's PCL,
# VTK, LibTorch, Ceres); what ASan sees there through our calls is reported like our own.
#   scripts/check_sanitizers.sh                  build, tests, example
#   scripts/check_sanitizers.sh -R Reliability   ctest arguments replace the full suite
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh > /dev/null
B=build-san
SAN="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake -S . -B $B -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_C_FLAGS="$SAN" \
  -DCMAKE_EXE_LINKER_FLAGS="$SAN" -DCMAKE_SHARED_LINKER_FLAGS="$SAN" -DPCL_NEURAL_SDF_BUILD_BENCHMARKS=OFF \
  > $B.cmake.log 2>&1 || { cat $B.cmake.log; exit 1; }
cmake --build $B -j"$(nproc)" > $B.build.log 2>&1 || { tail -30 $B.build.log; exit 1; }
# Leaks are not checked: VTK's and LibTorch's process-lifetime singletons are reported as leaks at exit.
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=0:halt_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest_args=("$@")
# PackageConfig links a plain consumer against the instrumented library: it needs the same -fsanitize flags.
[ ${#ctest_args[@]} -gt 0 ] || ctest_args=(-j2 -E PackageConfig)
(cd $B && ctest --timeout 3000 --output-on-failure "${ctest_args[@]}") > $B/ctest.log 2>&1
tests_rc=$?
PNS_BUILD=$B bash scripts/run_example.sh out/example-san > $B/example.log 2>&1
example_rc=$?
asan=$(cat $B/ctest.log $B/example.log | grep -c "ERROR: AddressSanitizer")
ubsan=$(cat $B/ctest.log $B/example.log | grep -c "runtime error:")
echo "tests: $(grep -E 'tests passed|tests failed' $B/ctest.log | tail -1) (rc $tests_rc)"
echo "README example: rc $example_rc"
echo "AddressSanitizer reports: $asan; UndefinedBehaviorSanitizer reports: $ubsan (logs: $B/ctest.log, $B/example.log)"
[ $tests_rc -eq 0 ] && [ $example_rc -eq 0 ] && [ "$asan" -eq 0 ] && [ "$ubsan" -eq 0 ]
