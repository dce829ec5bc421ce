#!/usr/bin/env bash
# skinvdb edit from the command line: a combined run (--json, channels, attributes, other
# channels untouched), a mask of another size (resampled, with a note), and the error
# convention for bad input: exit 2, one line "skinvdb: error: ...", empty stdout, no output
# file or temporary left behind. Inputs are made with oiiotool (openimageio-tools).
# Usage: test_edit_cli.sh path/to/skinvdb
set -u
BIN="$1"
. "$(dirname "$0")/lib.sh"
skin_test_init edit_cli out

if ! skin_require oiiotool python3; then skin_summary; exit $?; fi

# expect_error CODE FRAGMENT ARGS...: exit CODE, one stderr line with FRAGMENT, no stdout, $TMP/out empty.
expect_error() {
  local code="$1" fragment="$2"; shift 2
  skin_refuse --code "$code" --grep "$fragment" --clean "$TMP/out" -- "$@"
}

# ------------------------------------------------------------ inputs
C="$TMP/coef.exr"
oiiotool --pattern fill:topleft=0.05,0.5,0.03:topright=0.6,0.5,0.3:bottomleft=0.1,0.5,0.6:bottomright=0.9,0.5,0.9 \
  64x64 3 --chnames melanin,blend,hemoglobin -d float -o "$C"
oiiotool --pattern checker:width=16:height=16:color1=1,1,1:color2=0,0,0 64x64 1 -d uint8 -o "$TMP/mask.png"
oiiotool --pattern checker:width=8:height=8:color1=1,1,1:color2=0,0,0 32x32 1 -d uint8 -o "$TMP/mask32.png"
oiiotool --pattern constant:color=0.1,0.3,0.8 64x64 3 -d uint8 -o "$TMP/ink.png"
oiiotool --pattern constant:color=2 64x64 1 -d float -o "$TMP/mask_bright.exr"
oiiotool --pattern constant:color=0.05 16x16 1 --chnames thickness -d float -o "$TMP/thick.exr"
oiiotool --pattern constant:color=0.5,0.5,0.5 8x8 3 -d float -o "$TMP/rgb.exr"
oiiotool --pattern constant:color=-1,0.5,0.5 8x8 3 --chnames melanin,blend,hemoglobin -d float --powc 0.5,1,1 -o "$TMP/nan.exr"
oiiotool --pattern constant:color=0.05,1.5,0.03 8x8 3 --chnames melanin,blend,hemoglobin -d float -o "$TMP/range.exr"
echo "not an image" >"$TMP/junk.png"

# ------------------------------------------------------------ a combined run
OUT="$TMP/good.exr"
if "$BIN" edit "$C" -o "$OUT" --tan 2 --freckles 20 --seed 3 --vitiligo "$TMP/mask.png" --feather 1.5 --flush 1.5 \
    --oxygenation 0.9 --thickness-mm 0.08 --tattoo "$TMP/ink.png" --json >"$TMP/summary.json" 2>"$TMP/stderr"; then
  ok
  python3 - "$TMP/summary.json" <<'PY' && ok || bad "summary: $(cat "$TMP/summary.json")"
import json, sys
s = json.load(open(sys.argv[1]))
edits = [e["edit"] for e in s["edits"]]
assert edits == ["thickness", "tan", "freckles", "vitiligo", "flush", "oxygenation", "tattoo"], edits
assert s["width"] == 64 and s["height"] == 64
for c in ["melanin", "blend", "hemoglobin", "thickness", "oxygenation", "ink_r", "ink_g", "ink_b"]:
    assert c in s["channels"], c
assert s["edits"][1]["clamped"] > 0
PY
  info=$(oiiotool --info -v "$OUT")
  echo "$info" | grep -q 'ink_depth_min_mm: 0.3' && ok || bad "no ink_depth_min_mm attribute: $info"
  echo "$info" | grep -q 'skinvdb_edits: "thickness-mm 0.08; tan 2' && ok || bad "no edit history: $info"
  # blend is untouched by every edit
  oiiotool "$OUT" --ch blend "$C" --ch blend --diff --fail 0 >/dev/null && ok || bad "blend changed"
else
  bad "combined edit failed: $(cat "$TMP/stderr")"
fi

# --tan alone leaves blend and hemoglobin identical, changes melanin
"$BIN" edit "$C" -o "$TMP/tan.exr" --tan 2 >/dev/null 2>&1 && ok || bad "--tan 2 failed"
oiiotool "$TMP/tan.exr" --ch blend,hemoglobin "$C" --ch blend,hemoglobin --diff --fail 0 >/dev/null && ok || bad "tan changed blend/hemoglobin"
oiiotool "$TMP/tan.exr" --ch melanin "$C" --ch melanin --diff --fail 0 >/dev/null && bad "tan left melanin alone" || ok

# a mask of another size is resampled, with one note on stderr
if "$BIN" edit "$C" -o "$TMP/vit.exr" --vitiligo "$TMP/mask32.png" >/dev/null 2>"$TMP/stderr"; then
  grep -q "mask32.png: 32x32 resampled bilinearly to the texture's 64x64" "$TMP/stderr" && ok || bad "no resample note: $(cat "$TMP/stderr")"
else bad "vitiligo with a 32x32 mask failed: $(cat "$TMP/stderr")"; fi
# a thickness map of another size likewise
"$BIN" edit "$C" -o "$TMP/thick_out.exr" --thickness-map "$TMP/thick.exr" >/dev/null 2>"$TMP/stderr" && ok || bad "thickness map: $(cat "$TMP/stderr")"

# ------------------------------------------------------------ bad input
O="$TMP/out/o.exr"
expect_error 2 "missing.exr: no such file" edit "$TMP/missing.exr" -o "$O" --tan 2
expect_error 2 "nomask.png: no such file" edit "$C" -o "$O" --vitiligo "$TMP/nomask.png"
expect_error 2 "junk.png" edit "$C" -o "$O" --tattoo "$TMP/junk.png"
expect_error 2 "--tan: -1 is not a factor" edit "$C" -o "$O" --tan -1
expect_error 2 "--tan: nan is not a factor" edit "$C" -o "$O" --tan nan
expect_error 2 "--tan: expected a number" edit "$C" -o "$O" --tan lots
expect_error 2 "--flush: -2 is not a factor" edit "$C" -o "$O" --flush -2
expect_error 2 "--oxygenation: 2 is not a fraction" edit "$C" -o "$O" --oxygenation 2
expect_error 2 "--thickness-mm: 0 is not in" edit "$C" -o "$O" --thickness-mm 0
expect_error 2 "--freckles: -3 is not a count" edit "$C" -o "$O" --freckles -3
expect_error 2 "--feather: -1 is not a radius" edit "$C" -o "$O" --vitiligo "$TMP/mask.png" --feather -1
expect_error 2 "--feather: 1000 is not a radius" edit "$C" -o "$O" --vitiligo "$TMP/mask.png" --feather 1000
expect_error 2 "--vitiligo-floor: only with --vitiligo" edit "$C" -o "$O" --vitiligo-floor 0.1
expect_error 2 "--ink-depth-mm: 0.9,0.3 is not a band" edit "$C" -o "$O" --tattoo "$TMP/ink.png" --ink-depth-mm 0.9,0.3
expect_error 2 "--ink-depth-mm: expected a,b" edit "$C" -o "$O" --tattoo "$TMP/ink.png" --ink-depth-mm 0.3
expect_error 2 "--ink-density: 0 is not in" edit "$C" -o "$O" --tattoo "$TMP/ink.png" --ink-density 0
expect_error 2 "--thickness-mm: give either" edit "$C" -o "$O" --thickness-mm 0.1 --thickness-map "$TMP/thick.exr"
expect_error 2 "mask_bright.exr: mask value 2" edit "$C" -o "$O" --flush 2 --flush-mask "$TMP/mask_bright.exr"
expect_error 2 "rgb.exr: missing channel 'melanin'" edit "$TMP/rgb.exr" -o "$O" --tan 2
expect_error 2 "nan.exr: channel 'melanin' is nan" edit "$TMP/nan.exr" -o "$O" --tan 2
expect_error 2 "range.exr: channel 'blend' is 1.5" edit "$TMP/range.exr" -o "$O" --tan 2
expect_error 2 "no edit given" edit "$C" -o "$O"
expect_error 2 "-o: required" edit "$C" --tan 2
expect_error 2 "must be an .exr" edit "$C" -o "$TMP/out/o.png" --tan 2
expect_error 2 "unknown option" edit "$C" -o "$O" --tanning 2

# help
"$BIN" help edit | grep -q -- "--tattoo INK" && ok || bad "help edit lacks --tattoo"

skin_summary
