#!/usr/bin/env bash
# CLI conventions (SPEC §8): bad input or usage → exit 2, exactly one line
# "skinvdb: error: ..." on stderr, nothing on stdout, no output file left behind.
# Usage: test_cli.sh path/to/skinvdb   (SKIN_FILM_STATS: tests/cli/film_stats; python3 for the
# --json checks: skipped without it, failed under CI)
set -u
BIN="$1"
FS="${SKIN_FILM_STATS:-}"
. "$(dirname "$0")/lib.sh"
skin_test_init cli
[ -x "$FS" ] || bad "SKIN_FILM_STATS ('$FS') is not the film_stats helper"

# expect_error CODE [--creates FILE] -- ARGS...: exit CODE, one error line, empty stdout, FILE
# (and a temporary beside it) absent.
expect_error() {
  local code="$1"; shift
  local creates=()
  if [ "$1" = "--creates" ]; then creates=(--absent "$2"); shift 2; fi
  [ "$1" = "--" ] && shift
  skin_refuse --code "$code" "${creates[@]}" -- "$@"
}

# expect_ok ARGS...: exit 0 (output in $TMP/stdout, $TMP/stderr).
expect_ok() { skin_run "$@"; }

# ------------------------------------------------------------ dispatch and help
expect_ok --version
grep -q '^skinvdb [0-9]' "$TMP/stdout" && ok || bad "--version output: $(cat "$TMP/stdout")"
expect_ok help
grep -q 'bio' "$TMP/stdout" && ok || bad "help does not list bio"
expect_ok help bio
grep -q -- '--melanin' "$TMP/stdout" && ok || bad "help bio does not document --melanin"
expect_ok bio --help
expect_error 2 -- frobnicate
expect_error 2 -- help frobnicate
"$BIN" >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "no arguments should exit 2"

# ------------------------------------------------------------ bio
BIO=(bio --melanin 0.02 --blend 0.5 --hemoglobin 0.025)
expect_ok "${BIO[@]}"
expect_ok "${BIO[@]}" --json
if skin_require python3; then
  python3 - "$TMP/stdout" <<'PY' && ok || bad "bio --json keys or values wrong"
import json, sys
d = json.load(open(sys.argv[1]))
for k in ("mu_a_epidermis", "mu_a_dermis", "mu_s_epidermis", "mu_s_dermis"):
    assert len(d[k]) == 3 and all(v > 0 for v in d[k]), k
assert d["melanin"] == 0.02 and d["blend"] == 0.5 and d["hemoglobin"] == 0.025 and d["oxygenation"] == 0.75
# Eq. 4 at R: 0.02 * (0.5 * 22.150 + 0.5 * 8.875) + 0.98 * 0.02663
assert abs(d["mu_a_epidermis"][0] - (0.02 * (0.5 * 22.150 + 0.5 * 8.875) + 0.98 * 0.02663)) < 1e-3
assert abs(d["mu_s_dermis"][2] - 5.4101) < 5e-3
PY
fi
expect_error 2 -- "${BIO[@]}" --bogus
expect_error 2 -- "${BIO[@]}" --oxygenation
expect_error 2 -- bio --melanin 1.5 --blend 0.5 --hemoglobin 0.025
expect_error 2 -- bio --melanin nan --blend 0.5 --hemoglobin 0.025
expect_error 2 -- bio --melanin abc --blend 0.5 --hemoglobin 0.025
expect_error 2 -- bio --melanin 0.02 --blend -0.1 --hemoglobin 0.025
expect_error 2 -- bio --melanin 0.02 --blend 0.5
expect_error 2 -- "${BIO[@]}" --g 1
expect_error 2 -- "${BIO[@]}" stray-argument

# ------------------------------------------------------------ slab
expect_error 2 -- slab --mua-dermis -1,0,0
expect_error 2 -- slab --thickness-mm 0
expect_error 2 -- slab --roughness 1.5
expect_error 2 -- slab --g nan
expect_error 2 -- slab --mus-epidermis 1,2
expect_error 2 -- slab --estimator magic
expect_error 2 -- slab --paths 0
expect_ok slab --paths 2000 --threads 1 --json
if skin_require python3; then
  python3 - "$TMP/stdout" <<'PY' && ok || bad "slab --json keys or values wrong"
import json, sys
d = json.load(open(sys.argv[1]))
for k in ("rd", "rd_stderr", "tt", "specular"):
    assert len(d[k]) == 3, k
assert d["paths"] == 2000 and d["seconds"] > 0 and d["events_per_second"] > 0
assert 0.2 < d["rd"][0] < 0.7 and d["rd"][0] > d["rd"][2]
PY
fi

# ------------------------------------------------------------ render: bad scenes
scene() { printf '%s\n' "$2" > "$TMP/$1.json"; }
GOOD_CAMERA='"camera": {"from": [0, 0, 5], "to": [0, 0, 0], "resolution": [8, 8]}'
GOOD_LIGHT='"lights": [{"type": "background", "radiance": [1, 1, 1]}]'
scene good "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 8}}], \"integrator\": {\"spp\": 1}}"
scene unknown_key "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [], \"integratr\": {}}"
scene wrong_type "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1}, \"roughness\": \"rough\"}]}"
scene missing_mesh "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [{\"type\": \"skin\", \"mesh\": \"nowhere.obj\"}]}"
scene huge "{\"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"resolution\": [100000, 100000]}, $GOOD_LIGHT}"
scene syntax "{\"camera\": {\"from\": [0, 0, 5],, }"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n' > "$TMP/open.obj"
scene open_mesh "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [{\"type\": \"skin\", \"mesh\": \"open.obj\"}]}"
scene bad_nee "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [], \"integrator\": {\"nee\": \"everywhere\"}}"
scene bad_guide "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [], \"integrator\": {\"guide\": \"always\"}}"
expect_ok render "$TMP/good.json" -o "$TMP/good.exr" --threads 1
[ -s "$TMP/good.exr" ] && [ -s "$TMP/good.png" ] && ok || bad "render did not write good.exr and good.png"
for s in unknown_key wrong_type missing_mesh huge syntax open_mesh bad_nee bad_guide; do
  expect_error 2 --creates "$TMP/$s.exr" -- render "$TMP/$s.json" -o "$TMP/$s.exr"
done
expect_error 2 --creates "$TMP/none.exr" -- render "$TMP/does_not_exist.json" -o "$TMP/none.exr"
expect_error 2 --creates "$TMP/g2.exr" -- render "$TMP/good.json" -o "$TMP/g2.exr" --crop 0,0,9,9
expect_error 2 --creates "$TMP/g3.exr" -- render "$TMP/good.json" -o "$TMP/g3.exr" --spp -1
expect_error 2 --creates "$TMP/g4.exr" -- render "$TMP/good.json" -o "$TMP/g4.exr" --spp 0
expect_error 2 -- render "$TMP/good.json"
expect_error 2 --creates "$TMP/g4.exr" -- render "$TMP/good.json" -o "$TMP/g4.exr" --nee everywhere
expect_error 2 --creates "$TMP/g5.exr" -- render "$TMP/good.json" -o "$TMP/g5.exr" --estimator chromatik
expect_error 2 --creates "$TMP/g6.exr" -- render "$TMP/good.json" -o "$TMP/g6.exr" --guide sometimes

# ------------------------------------------------------------ render: Ctrl-C saves a valid partial image
# The partial EXR holds a positive spp below the requested one, and its pixels are a render:
# pooled means per channel over the sphere's pixels within 4σ of a full render of that spp
# with another seed (film_stats agree).
"$BIN" render "$TMP/good.json" -o "$TMP/partial.exr" --no-png --spp 1000000 --threads 1 >/dev/null 2>"$TMP/int.err" &
pid=$!
sleep 3
kill -INT "$pid"
wait "$pid"
rc=$?
[ "$rc" -eq 1 ] && ok || bad "interrupted render exited $rc, expected 1: $(cat "$TMP/int.err")"
if [ -s "$TMP/partial.exr" ] && "$FS" info "$TMP/partial.exr" >"$TMP/partial.txt" 2>&1; then
  read -r _ spp _ range _ <"$TMP/partial.txt"
  echo "  partial.exr: $(cat "$TMP/partial.txt")" >&2
  if [ "$spp" -gt 0 ] && [ "$spp" -lt 1000000 ] && [ "${range%%..*}" = "$spp" ]; then ok
  else bad "partial EXR: spp '$spp', per-pixel samples $range: expected 0 < spp < 1000000, the smallest count"; fi
  expect_ok render "$TMP/good.json" -o "$TMP/full.exr" --no-png --spp "$spp" --seed 2 --threads 1
  if "$FS" agree "$TMP/partial.exr" "$TMP/full.exr" --mask depth >"$TMP/agree" 2>&1; then ok; sed 's/^/  /' "$TMP/agree" >&2
  else bad "the partial render's pixels differ from a full render of its spp: $(cat "$TMP/agree")"; fi
else
  bad "interrupted render left no readable EXR: $(cat "$TMP/partial.txt" 2>/dev/null)"
fi
ls -a "$TMP" | grep -q 'skinvdb-tmp' && bad "interrupted render left a temporary" || ok

# ------------------------------------------------------------ compare
"$BIN" render "$TMP/good.json" -o "$TMP/c1.exr" --no-png --spp 2 --seed 1 >/dev/null 2>&1
"$BIN" render "$TMP/good.json" -o "$TMP/c2.exr" --no-png --spp 2 --seed 2 >/dev/null 2>&1
expect_ok compare "$TMP/c1.exr" "$TMP/c2.exr" --json --heatmap "$TMP/heat.png"
[ -s "$TMP/heat.png" ] && ok || bad "compare --heatmap wrote no PNG"
expect_ok compare "$TMP/c1.exr" "$TMP/c1.exr" --json
grep -q '"ssim": 1.0' "$TMP/stdout" && ok || bad "compare of identical images: SSIM not 1"
scene big "{\"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"resolution\": [9, 8]}, $GOOD_LIGHT, \"integrator\": {\"spp\": 1}}"
"$BIN" render "$TMP/big.json" -o "$TMP/c3.exr" --no-png >/dev/null 2>&1
expect_error 2 --creates "$TMP/h2.png" -- compare "$TMP/c1.exr" "$TMP/c3.exr" --heatmap "$TMP/h2.png"
expect_error 2 -- compare "$TMP/c1.exr" "$TMP/missing.exr"
expect_error 2 -- compare "$TMP/c1.exr"
# --noise: two seeds' renders of one frame; sizes must match, and it takes no heat map
expect_ok compare "$TMP/c1.exr" "$TMP/c2.exr" --noise --json
grep -q '"mask": "depth.Z"' "$TMP/stdout" && ok || bad "compare --noise did not use the depth mask"
expect_error 2 -- compare "$TMP/c1.exr" "$TMP/c3.exr" --noise
expect_error 2 --creates "$TMP/h3.png" -- compare "$TMP/c1.exr" "$TMP/c2.exr" --noise --heatmap "$TMP/h3.png"
expect_error 2 -- compare "$TMP/c1.exr" "$TMP/c2.exr" --noise --aov nosuch

# ------------------------------------------------------------ envmap, normal map
expect_error 2 --creates "$TMP/sky.exr" -- envmap -o "$TMP/sky.exr" --width 7
expect_error 2 -- envmap
expect_ok envmap -o "$TMP/sky.exr" --width 32
head -c 4096 /dev/urandom > "$TMP/garbage.png"
scene bad_normal_map "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 8}, \"normal_map\": \"garbage.png\"}]}"
expect_error 2 --creates "$TMP/bn.exr" -- render "$TMP/bad_normal_map.json" -o "$TMP/bn.exr"
expect_error 2 --creates "$TMP/bm.exr" -- render "$TMP/good.json" -o "$TMP/bm.exr" --majorant sideways
expect_error 2 --creates "$TMP/bv.exr" -- render "$TMP/good.json" -o "$TMP/bv.exr" --mode voxel

# uv mode reads the coefficient texture at build time: a texture without the coefficient
# channels (the RGB sky) or an unreadable file is bad input, named in one line.
scene uv_rgb "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 8}, \"mode\": \"uv\", \"coefficients\": \"sky.exr\"}]}"
scene uv_garbage "{$GOOD_CAMERA, $GOOD_LIGHT, \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 8}, \"coefficients\": \"garbage.png\"}]}"
expect_error 2 --creates "$TMP/uv1.exr" -- render "$TMP/uv_rgb.json" -o "$TMP/uv1.exr"
grep -q "sky.exr" "$TMP/stderr" && ok || bad "uv mode: the error does not name the texture: $(cat "$TMP/stderr")"
expect_error 2 --creates "$TMP/uv2.exr" -- render "$TMP/uv_garbage.json" -o "$TMP/uv2.exr" --mode uv

skin_summary
