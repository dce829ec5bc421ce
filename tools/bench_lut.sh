#!/usr/bin/env bash
# LUT benchmark (issue 7): build the default table (81 x 13 x 81 = 85,293 entries, sqrt
# spacing on Cm and Ch, 2^18 walks per channel) and print its build time, walks/s and standard
# error, next to what direct slab runs per entry would take (one `skinvdb slab` run
# with the same walks per channel, timed here, times the entry count).
#   tools/bench_lut.sh [threads]     (default 2; the target is minutes on 2 cores)
#   SKIN_BIN=path/to/skinvdb tools/bench_lut.sh   (use that binary, build nothing)
# Leaves the table in out/bench/skin.lut for the inversion timings below.
set -euo pipefail
cd "$(dirname "$0")/.."
threads="${1:-2}"
if [ -z "${SKIN_BIN:-}" ]; then
  [ -x build/skinvdb ] || bash tools/build.sh release >/dev/null
fi
BIN=${SKIN_BIN:-build/skinvdb}
mkdir -p out/bench
LUT=out/bench/skin.lut

$BIN lut build -o "$LUT" --threads "$threads" --json 2>/dev/null >/tmp/bench_lut_build.json
$BIN slab --melanin 0 --blend 0 --hemoglobin 0 --estimator per-channel --paths 262144 \
  --threads "$threads" --json 2>/dev/null >/tmp/bench_lut_slab.json
python3 - /tmp/bench_lut_build.json /tmp/bench_lut_slab.json "$threads" <<'PY'
import json, sys
b, s, threads = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3]
sec = b["settings"]["seconds"]
direct = s["seconds"] * b["entries"]
print(f"lut build ({b['entries']} entries, {b['settings']['paths']} walks/channel, {threads} threads)")
print(f"  time                 {sec:10.1f} s")
print(f"  walks/s (3 channels) {b['paths_per_second']:10.3e}")
print(f"  entries/s            {b['entries'] / sec:10.3e}")
print(f"  stderr max (R G B)   " + " ".join(f"{v:.6f}" for v in b["stderr_max"]))
print(f"  stderr mean (R G B)  " + " ".join(f"{v:.6f}" for v in b["stderr_mean"]))
print(f"  direct slab runs     {direct / 3600:10.1f} h estimated ({s['seconds']:.2f} s per entry)"
      f" -> white MC {direct / sec:.0f}x faster")
PY

# fast vs nearest vs mlp on the head albedo upscaled to 2048^2, with the table just built
bash tools/bench_invert.sh "$(dirname "$BIN")" "$LUT"
