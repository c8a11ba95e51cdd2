#!/usr/bin/env bash
# scripts/run-tests.sh: installs what is missing, builds, runs the whole test suite: every test
# in an optimised build, then the unit tests again under AddressSanitizer + UBSan, then every
# libFuzzer harness for a bounded time (KT_FUZZ_SECONDS each, default 15) in a clang build.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
jobs=$(nproc 2>/dev/null || echo 2)

echo "== release build: all tests"
scripts/build.sh build -DCMAKE_BUILD_TYPE=RelWithDebInfo
ctest --test-dir build --output-on-failure -j "$jobs"

echo "== sanitizer build (ASan + UBSan): unit tests"
scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=Debug -DKT_SANITIZE=ON -DKT_BUILD_BENCH=OFF
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" -L unit

echo "== fuzzing build (clang, libFuzzer + ASan + UBSan): every harness ${KT_FUZZ_SECONDS:-15} s"
CC=clang CXX=clang++ scripts/build.sh build-fuzz -DKT_FUZZ=ON -DKT_FUZZ_SECONDS="${KT_FUZZ_SECONDS:-15}"
ASAN_OPTIONS=detect_leaks=1 ctest --test-dir build-fuzz --output-on-failure -j "$jobs" -L fuzz
