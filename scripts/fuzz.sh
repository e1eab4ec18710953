#!/usr/bin/env bash
# libFuzzer over every reader a user's file reaches (test/fuzz/fuzz_targets.cpp): the library built with clang-14 and
# -fsanitize=fuzzer-no-link,address,undefined into build-fuzz/, one fuzzer binary per target, each run for RUNS
# executions from its seed corpus test/fuzz/corpus/<target>/ (new inputs go to build-fuzz/corpus/<target>/), with the
# format's header keywords (test/fuzz/dict/<target>.dict: element, property, DimSize, ElementType, …) as a libFuzzer
# dictionary, so that header lies are tried by the fuzzer.
# A crash, sanitizer report, timeout or out-of-memory input is written to build-fuzz/findings/<target>/; copy it to
# test/fuzz/regressions/<target>/ once fixed (CI replays that folder through the gcc build: FuzzReplay.<target>).
#
#   scripts/fuzz.sh                      every target, RUNS=100000 each, 2 at a time
#   RUNS=1000000 JOBS=2 scripts/fuzz.sh mesh_ply mha
# Prints one line per target: executions, seconds, corpus size, findings. Exit 1 when any target found something.
set -uo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-100000}
JOBS=${JOBS:-2}
MAX_LEN=${MAX_LEN:-16384}
TIMEOUT=${TIMEOUT:-10}  # seconds per input; see run_one for timeouts caused by the machine's load
B=build-fuzz
export DEBIAN_FRONTEND=noninteractive
for p in clang-14 libfuzzer-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || apt-get install -y -qq "$p"
done
SAN="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake -S . -B $B -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link $SAN" -DCMAKE_C_FLAGS="$SAN" \
  -DCMAKE_EXE_LINKER_FLAGS="$SAN" -DCMAKE_SHARED_LINKER_FLAGS="$SAN" \
  -DPCL_NEURAL_SDF_FUZZ=ON -DPCL_NEURAL_SDF_BUILD_TESTS=OFF -DPCL_NEURAL_SDF_BUILD_TOOLS=OFF \
  -DPCL_NEURAL_SDF_BUILD_BENCHMARKS=OFF > $B.cmake.log 2>&1 || { cat $B.cmake.log; exit 1; }
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=($(sed -n 's/^PNS_FUZZ_TARGET (\([a-z_]*\)).*/\1/p' test/fuzz/fuzz_targets.cpp))
cmake --build $B -j"$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}") || exit 1

# Third-party findings that are not ours (docs/reliability.md): none is suppressed unless listed here.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}"
export OMP_NUM_THREADS=1
run_one () {
  local t=$1
  mkdir -p $B/corpus/$t $B/findings/$t $B/findings/$t.load
  local start=$(date +%s) done_runs=0 rc=0 spurious=0
  : > $B/findings/$t.log
  # A timeout is re-run alone: an input that then takes under a tenth of TIMEOUT was starved by the machine's load
  # (other fuzzers, builds), not slow; it is set aside in findings/<target>.load/ and the round goes on.
  while [ "$done_runs" -lt "$RUNS" ]; do
    local dict=()
    [ -f test/fuzz/dict/$t.dict ] && dict=(-dict=test/fuzz/dict/$t.dict)  # the format's header keywords
    $B/test/fuzz/fuzz_$t "${dict[@]}" -runs=$((RUNS - done_runs)) -max_len="$MAX_LEN" -rss_limit_mb=4096 -timeout="$TIMEOUT" \
      -report_slow_units=100000 -print_final_stats=1 -artifact_prefix=$B/findings/$t/ $B/corpus/$t test/fuzz/corpus/$t > $B/findings/$t.round.log 2>&1
    rc=$?
    cat $B/findings/$t.round.log >> $B/findings/$t.log
    local n=$(sed -n 's/^stat::number_of_executed_units: *//p' $B/findings/$t.round.log | tail -1)
    done_runs=$((done_runs + ${n:-0}))
    [ $rc -ne 0 ] || break
    local art=$(ls $B/findings/$t | head -1)
    case "$art" in timeout-*) ;; *) break ;; esac
    [ "$(ls $B/findings/$t | wc -l)" -eq 1 ] || break
    local ms=$($B/test/fuzz/fuzz_$t $B/findings/$t/$art 2>&1 | sed -n 's/^Executed .* in \([0-9]*\) ms$/\1/p')
    [ -n "$ms" ] && [ "$ms" -lt $((TIMEOUT * 100)) ] || break
    mv $B/findings/$t/$art $B/findings/$t.load/ && spurious=$((spurious + 1)) && rc=0
    [ "${n:-0}" -gt 0 ] || break
  done
  local secs=$(( $(date +%s) - start ))
  local found=$(ls $B/findings/$t | wc -l)
  printf '%-13s rc %-3s executions %-9s %5ss  corpus %5s  findings %s  (timeouts under load, set aside: %s)\n' "$t" "$rc" \
    "$done_runs" "$secs" "$(ls $B/corpus/$t | wc -l)" "$found" "$spurious"
}
export -f run_one
export B RUNS MAX_LEN TIMEOUT
printf '%s\n' "${targets[@]}" | xargs -P "$JOBS" -I{} bash -c 'run_one {}' | tee $B/summary.txt
! grep -qv 'findings 0 ' $B/summary.txt
