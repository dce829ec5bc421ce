#!/usr/bin/env bash
# Rendering one frame across processes with GNU parallel (docs/distributed.md), on
# localhost: parts by seed merge into one render with the summed spp in every pixel whose
# pixels are a render of that spp (pooled means per channel over the sphere within 4σ of an
# independent render with another seed: film_stats agree); parts by crop stitch into
# exactly the pixels of the full-frame render (same seed, same samples).
# Usage: test_parallel.sh path/to/skinvdb   (SKIN_FILM_STATS: tests/cli/film_stats; needs GNU
# parallel, python3 and oiiotool: skipped without them, failed under CI)
set -u
BIN="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
FS="${SKIN_FILM_STATS:-}"
. "$(dirname "$0")/lib.sh"
skin_test_init parallel
if ! skin_require parallel python3 oiiotool; then skin_summary; exit $?; fi
[ -x "$FS" ] || { bad "SKIN_FILM_STATS ('$FS') is not the film_stats helper"; skin_summary; exit 1; }
cat > "$TMP/scene.json" <<'JSON'
{"unit_mm": 10,
 "camera": {"from": [0, 0, 5], "to": [0, 0, 0], "fov": 30, "resolution": [32, 24]},
 "lights": [{"type": "background", "radiance": [0.5, 0.5, 0.5]},
            {"type": "directional", "direction": [-0.3, -0.5, -1], "irradiance": [2, 2, 2]}],
 "objects": [{"type": "skin", "sphere": {"center": [0, 0, 0], "radius": 1, "subdivisions": 16}}],
 "integrator": {"spp": 2}}
JSON
cd "$TMP"

# By seed: four processes, seeds 1..4, 8 spp each.
if parallel --will-cite -j 2 --halt now,fail=1 "$BIN" render scene.json --seed {} --spp 8 --threads 1 --no-png -o seed{}.exr \
     '>/dev/null 2>&1' ::: 1 2 3 4; then ok; else bad "parallel render by seed failed"; fi
if "$BIN" merge seed1.exr seed2.exr seed3.exr seed4.exr -o merged.exr --json >merge.json 2>merge.err; then ok
else bad "merge by seed: $(cat merge.err)"; fi
python3 - <<'PY' && ok || bad "merged render is not 32 spp over seeds 1-4"
import json
d = json.load(open("merge.json"))
assert d["spp"] == 32, d
PY
"$FS" info merged.exr | grep -q '^spp 32 samples 32\.\.32 ' && ok || bad "merged.exr: not 32 samples in every pixel: $("$FS" info merged.exr 2>&1)"
"$BIN" render scene.json --seed 5 --spp 32 --threads 1 --no-png -o single.exr >/dev/null 2>&1 && ok || bad "32 spp render failed"
if "$FS" agree merged.exr single.exr --mask depth >agree.txt 2>&1; then ok; sed 's/^/  /' agree.txt >&2
else bad "the merge of four seeds differs from a render of 32 spp: $(cat agree.txt)"; fi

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
