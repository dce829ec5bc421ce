#!/usr/bin/env bash
# Fuzz the loaders with libFuzzer (clang, AddressSanitizer + UndefinedBehaviorSanitizer).
#   tools/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 60 s; all targets)
# Targets: scene (JSON), mesh (OBJ/PLY/OFF), mtl (the material library an OBJ names), nvdb
# (NanoVDB grids), image (PNG/EXR/JPEG), lut (.lut tables), exr (coefficient textures,
# attributes, partial renders), envmap (environment maps), vdb (OpenVDB through the walk of
# the file), sidecar (.nvdb.json, as `info` and the ink band read it), mlp (MLP weights).
# Seeds: tests/fuzz/corpus/<target>/ (+ generated NanoVDB grids).
# New inputs go to build-fuzz/corpus/<target>/; a crash leaves build-fuzz/crash-* and
# fails the run — fix it and add the input to tests/fuzz/corpus/<target>/ as a regression.
# After a campaign, keep what it found (a minimal set: libFuzzer's -merge=1):
#   tools/fuzz.sh merge [TARGET...]   build-fuzz/corpus/<t>/ merged into tests/fuzz/corpus/<t>/
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(scene mesh mtl nvdb image lut exr envmap vdb sidecar mlp)
merge=0
[ "$seconds" = merge ] && merge=1 && seconds=0
build=build-fuzz
CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSKIN_SANITIZE=ON -DSKIN_FUZZ=ON >/dev/null
present=()
for t in "${targets[@]}"; do
  [ -f "tests/fuzz/fuzz_$t.c" ] && present+=("$t") || echo "fuzz: no target '$t', skipped" >&2
done
cmake --build "$build" -j "$(nproc)" --target "${present[@]/#/fuzz_}" make_nvdb
mkdir -p "$build/seeds/nvdb"
"$build/tests/make_nvdb" "$build/seeds/nvdb"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0" # library leaks, each explained there
status=0
for t in "${present[@]}"; do
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  seeds=("tests/fuzz/corpus/$t")
  [ "$t" = nvdb ] && seeds+=("$build/seeds/nvdb")
  maxlen=65536
  [ "$t" = nvdb ] && maxlen=4000000
  [ "$t" = vdb ] && maxlen=400000 # a voxelize .vdb of four small grids is 300 KB
  if [ "$merge" = 1 ]; then
    # Only what adds coverage to the committed corpus (and the generated seeds) joins it, and
    # only files up to 64 KB: the committed corpus replays in ctest and stays small.
    echo "== merge $t"
    work="$build/merge/$t"
    rm -rf "$work" && mkdir -p "$work"
    for s in "${seeds[@]}"; do cp "$s"/* "$work"/ 2>/dev/null || true; done
    ls "$work" >"$build/merge_$t.before"
    if (cd "$build" && TMPDIR="$PWD" "./tests/fuzz/fuzz_$t" -merge=1 -max_len="$maxlen" -timeout=20 -rss_limit_mb=4096 \
          "merge/$t" "corpus/$t" 2>"merge_$t.log"); then
      added=0
      for f in $(ls "$work" | comm -13 "$build/merge_$t.before" -); do
        if [ "$(stat -c %s "$work/$f")" -le 65536 ]; then cp "$work/$f" "tests/fuzz/corpus/$t/$f"; added=$((added + 1)); fi
      done
      echo "merge $t: $added files added to tests/fuzz/corpus/$t ($(du -sh "tests/fuzz/corpus/$t" | cut -f1))"
    else
      echo "merge $t: FAILED — see $build/merge_$t.log" >&2
      status=1
    fi
    continue
  fi
  # SKIN_FUZZ_RUNS=1 (CI): a fixed number of inputs per target as well as the fixed seed, so
  # that a given tree fuzzes exactly the same inputs every run (a red smoke run is a finding
  # that reproduces, never bad luck); the counts fit in about the seconds given.
  runs=-1
  if [ "${SKIN_FUZZ_RUNS:-0}" = 1 ]; then
    case "$t" in
      scene | lut) runs=100000 ;; mesh | sidecar | mlp) runs=20000 ;; mtl) runs=2000 ;; nvdb) runs=200 ;;
      image | vdb) runs=100 ;; exr | envmap) runs=30 ;; # OpenImageIO: 0.1-0.3 s an input
    esac
  fi
  echo "== fuzz $t: ${seconds}s"
  # a fixed seed (SKIN_FUZZ_SEED, default 1): a given tree fuzzes the same inputs every run
  if ! (cd "$build" && TMPDIR="$PWD" "./tests/fuzz/fuzz_$t" -seed="${SKIN_FUZZ_SEED:-1}" -runs="$runs" -max_total_time="$seconds" -max_len="$maxlen" \
        -timeout=20 -rss_limit_mb=4096 -print_final_stats=1 "corpus/$t" "${seeds[@]/#/../}" 2>"fuzz_$t.log"); then
    echo "fuzz $t: FAILED — see $build/fuzz_$t.log and $build/crash-*" >&2
    tail -40 "$build/fuzz_$t.log" >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "$build/fuzz_$t.log" | tail -2
  fi
done
exit $status
