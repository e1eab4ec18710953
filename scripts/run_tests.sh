#!/usr/bin/env bash
# The test command: install, build, run every test (GoogleTest under ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build
# Two tests at a time, each with one BLAS thread: two training tests with 2 OpenBLAS threads each would put
# 4 spinning threads on 2 cores (oversubscription is slower than 1 thread).
export PCL_NEURAL_SDF_BLAS_THREADS=${PCL_NEURAL_SDF_BLAS_THREADS:-1}
ctest --output-on-failure -j"$(nproc)" --timeout 1500
