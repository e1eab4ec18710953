#!/usr/bin/env bash
# The test command: install, build, run every test (GoogleTest under ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build
# Tests that run the reconstruction use both cores themselves; -j2 keeps the tool tests overlapping them.
ctest --output-on-failure -j2 --timeout 1500
