#!/usr/bin/env bash
# Install what is missing, build, and run every test through ctest — twice: a Release
# build with warnings as errors, then the same tests under AddressSanitizer +
# UndefinedBehaviorSanitizer — and a short libFuzzer smoke run of every loader.
#   tools/test.sh            all three
#   tools/test.sh release    only the Release build
#   tools/test.sh asan       only the sanitizer build
#   tools/test.sh fuzz       only the fuzz smoke run (clang + libFuzzer: a fixed seed and a
#                            fixed number of inputs per target, at most SKIN_FUZZ_SECONDS each, 15)
# With no argument: release, asan, then the fuzz smoke run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
configs=("${@:-release asan fuzz}")
read -r -a configs <<<"${configs[*]}"
jobs="$(nproc 2>/dev/null || echo 2)"
for config in "${configs[@]}"; do
  if [ "$config" = fuzz ]; then
    echo "== fuzz: smoke run"
    SKIN_FUZZ_RUNS=1 bash tools/fuzz.sh "${SKIN_FUZZ_SECONDS:-15}"
    continue
  fi
  echo "== $config: build"
  bash tools/build.sh "$config"
  dir=build; [ "$config" = asan ] && dir=build-asan
  echo "== $config: test"
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  (cd "$dir" && ctest --output-on-failure -j "$jobs")
done
