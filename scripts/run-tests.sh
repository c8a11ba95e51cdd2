#!/usr/bin/env bash
# scripts/run-tests.sh: installs what is missing, builds, runs the whole test suite: every test
# in an optimised build, the valgrind label on it, then every test again (benchmarks off)
# under AddressSanitizer + UBSan, then every libFuzzer harness for a bounded time (KT_FUZZ_SECONDS
# each, default 10; seed KT_FUZZ_SEED, default 1) in a clang build. Prints each stage's wall time.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
jobs=$(nproc 2>/dev/null || echo 2)
start=$SECONDS
stage() { echo "== $1"; stage_start=$SECONDS; }
done_stage() { echo "== $1: $((SECONDS - stage_start)) s (total $((SECONDS - start)) s)"; }

stage "release build: all tests but valgrind"
scripts/build.sh build -DCMAKE_BUILD_TYPE=RelWithDebInfo
ctest --test-dir build --output-on-failure -j "$jobs" -LE valgrind
done_stage "release"

stage "valgrind: readers' bad-input replays and the units under the commands"
ctest --test-dir build --output-on-failure -j "$jobs" -L valgrind
done_stage "valgrind"

# KT_TEST_QUICK: the tests with a lighter mode use it here (tests/cli/test_faults.c: 4 kill
# trials per command instead of 10).
stage "sanitizer build (ASan + UBSan): every test"
scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=Debug -DKT_SANITIZE=ON -DKT_BUILD_BENCH=OFF
KT_TEST_QUICK=1 ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" -LE valgrind
done_stage "sanitizer"

stage "fuzzing build (clang, libFuzzer + ASan + UBSan): every harness ${KT_FUZZ_SECONDS:-10} s"
CC=clang CXX=clang++ scripts/build.sh build-fuzz -DKT_FUZZ=ON -DKT_FUZZ_SECONDS="${KT_FUZZ_SECONDS:-10}" \
  -DKT_FUZZ_SEED="${KT_FUZZ_SEED:-1}"
ASAN_OPTIONS=detect_leaks=1 ctest --test-dir build-fuzz --output-on-failure -j "$jobs" -L fuzz
done_stage "fuzzing"
