#!/usr/bin/env bash
# Rendering one frame across processes with GNU parallel (docs/distributed.md), on
# localhost: parts by seed merge into one render with the summed spp; parts by crop
# stitch into exactly the pixels of the full-frame render (same seed, same samples).
# Usage: test_parallel.sh path/to/skinvdb
set -u
BIN="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
. "$(dirname "$0")/lib.sh"
skin_test_init parallel

if ! command -v parallel >/dev/null; then
  echo "GNU parallel is not installed (tools/setup.sh installs it)" >&2
  echo "0 passed, 1 failed"
  exit 1
fi
cat > "$TMP/scene.json" <<'JSON'
{"unit_mm": 10,
 "camera": {"from": [0, 0, 5], "to": [0, 0, 0], "fov": 30, "resolution": [32, 24]},
 "lights": [{"type": "background", "radiance": [0.5, 0.5, 0.5]},
            {"type": "directional", "direction": [-0.3, -0.5, -1], "irradiance": [2, 2, 2]}],
 "objects": [{"type": "skin", "sphere": {"center": [0, 0, 0], "radius": 1, "subdivisions": 16}}],
 "integrator": {"spp": 2}}
JSON
cd "$TMP"

# By seed: four processes, seeds 1..4.
if parallel --will-cite -j 2 --halt now,fail=1 "$BIN" render scene.json --seed {} --threads 1 --no-png -o seed{}.exr \
     '>/dev/null 2>&1' ::: 1 2 3 4; then ok; else bad "parallel render by seed failed"; fi
if "$BIN" merge seed1.exr seed2.exr seed3.exr seed4.exr -o merged.exr --json >merge.json 2>merge.err; then ok
else bad "merge by seed: $(cat merge.err)"; fi
python3 - <<'PY' && ok || bad "merged render is not 8 spp over seeds 1-4"
import json
d = json.load(open("merge.json"))
assert d["spp"] == 8, d
PY

# By crop: four horizontal bands, same seed, then stitched; equal to the full frame.
"$BIN" render scene.json --seed 9 --threads 2 --no-png -o full.exr >/dev/null 2>&1 && ok || bad "full render failed"
if parallel --will-cite -j 2 --halt now,fail=1 "$BIN" render scene.json --seed 9 --threads 1 --no-png --crop 0,{1},32,{2} \
     -o band{1}.exr '>/dev/null 2>&1' ::: 0 6 12 18 :::+ 6 12 18 24; then ok; else bad "parallel render by crop failed"; fi
if "$BIN" merge band0.exr band6.exr band12.exr band18.exr -o stitched.exr >/dev/null 2>stitch.err; then ok
else bad "merge by crop: $(cat stitch.err)"; fi
# Identical pixels in every channel (metadata such as render time may differ).
if oiiotool full.exr stitched.exr --diff --fail 0 --warn 0 >diff.txt 2>&1; then ok
else bad "stitched crops differ from the full frame: $(tail -3 diff.txt)"; fi

skin_summary
