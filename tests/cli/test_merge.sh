#!/usr/bin/env bash
# `skinvdb merge` end to end (SPEC §8): parts written through skin_film by the make_parts
# helper (as `skinvdb render` would write them) are merged by seeds and by crops and
# compared with films of all samples at once; every refusal exits 2 with one error line
# naming the offending file, prints nothing on stdout and leaves no output or temporary.
# Usage: test_merge.sh path/to/skinvdb path/to/make_parts
set -u
BIN="$1"
PARTS="$2"
. "$(dirname "$0")/lib.sh"
skin_test_init merge out

# refuse NAMED_FILE ARGS...: exit 2, one error line naming NAMED_FILE, empty stdout,
# no out/ file (merge.exr, merge.png) and no temporary left in out/ (emptied first: the
# good merges write there).
refuse() {
  local named="$1"; shift
  rm -f "$TMP/out/"*
  skin_refuse --names "$named" --clean "$TMP/out" -- merge "$@"
}

# merge_ok ARGS...: exit 0.
merge_ok() { skin_run merge "$@"; }

# same A B TOL: the two files hold the same render (make_parts compares them).
same() {
  if "$PARTS" same "$1" "$2" "$3" >"$TMP/cmp" 2>&1; then ok; else bad "$1 vs $2: $(cat "$TMP/cmp")"; fi
}

# attr FILE KEY VALUE: the header attribute KEY of FILE is VALUE.
attr() {
  local got; got=$("$PARTS" attr "$1" "$2" 2>&1)
  if [ "$got" = "$3" ]; then ok; else bad "$1: attribute $2 is '$got', expected '$3'"; fi
}

P="$TMP"
"$PARTS" write "$P" || { echo "FAIL: make_parts could not write the parts" >&2; exit 1; }
OUT="$TMP/out/merge.exr"

# ------------------------------------------------------------ seeds: pooled samples
merge_ok "$P/seed1.exr" "$P/seed2.exr" -o "$OUT"
same "$OUT" "$P/seed12.exr" 1e-5
attr "$OUT" spp 8
attr "$OUT" seed "1,2"
attr "$OUT" merge seeds
attr "$OUT" render_seconds 4
grep -q 'seeds' "$TMP/stdout" && ok || bad "merge summary does not say seeds: $(cat "$TMP/stdout")"
cp "$OUT" "$P/merged12.exr"
# A merged file merges again; its seeds may not come back.
merge_ok "$P/merged12.exr" "$P/seed4.exr" -o "$OUT"
attr "$OUT" seed "1,2,4"
attr "$OUT" spp 10
refuse "$P/dup1.exr" "$P/merged12.exr" "$P/dup1.exr" -o "$OUT"

# ------------------------------------------------------------ crops: stitched
merge_ok "$P/right5.exr" "$P/left5.exr" -o "$OUT" --png "$TMP/out/merge.png" --exposure 1
same "$OUT" "$P/full5.exr" 0
attr "$OUT" crop_x0 0
attr "$OUT" crop_x1 40
attr "$OUT" spp 4
attr "$OUT" merge crops
[ -s "$TMP/out/merge.png" ] && ok || bad "no PNG preview written"
head -c 8 "$TMP/out/merge.png" | od -An -c | grep -q 'P   N   G' && ok || bad "the preview is not a PNG"

# One input: a copy. --half: smaller, close.
merge_ok "$P/seed1.exr" -o "$OUT"
same "$OUT" "$P/seed1.exr" 0
attr "$OUT" merge copy
merge_ok "$P/seed1.exr" "$P/seed2.exr" -o "$OUT" --half
same "$OUT" "$P/seed12.exr" 2e-3

# --json: one object on stdout.
merge_ok "$P/left5.exr" "$P/right5.exr" -o "$OUT" --json
if skin_require python3; then
  python3 - "$TMP/stdout" <<'PY' && ok || bad "merge --json keys or values wrong: $(cat "$TMP/stdout")"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["kind"] == "crops" and d["parts"] == 2 and d["spp"] == 4 and d["seed"] == "5", d
assert d["crop"] == [0, 0, 40, 24] and d["full_size"] == [40, 24] and d["png"] is None, d
assert d["mode"] == "voxel" and d["estimator"] == "spectral" and abs(d["render_seconds"] - 4.0) < 1e-12, d
PY
fi

# ------------------------------------------------------------ refusals
refuse "$P/wide.exr" "$P/seed1.exr" "$P/wide.exr" -o "$OUT"            # different frame
refuse "$P/nospp.exr" "$P/seed1.exr" "$P/nospp.exr" -o "$OUT"          # not a skinvdb render
refuse "$P/dup1.exr" "$P/seed1.exr" "$P/dup1.exr" -o "$OUT"            # seed 1 twice
refuse "$P/middle5.exr" "$P/left5.exr" "$P/middle5.exr" -o "$OUT"      # overlapping crops
refuse "$P/right7.exr" "$P/left5.exr" "$P/right7.exr" -o "$OUT"        # mixed: crop and seed differ
refuse "$P/left5.exr" "$P/seed1.exr" "$P/left5.exr" -o "$OUT"          # mixed: whole frame + crop
refuse "$P/farright5.exr" "$P/left5.exr" "$P/farright5.exr" -o "$OUT"  # a gap between crops
refuse "$P/nan.exr" "$P/seed1.exr" "$P/nan.exr" -o "$OUT"              # NaN pixel
refuse "$P/uv.exr" "$P/seed1.exr" "$P/uv.exr" -o "$OUT"                # another mode
refuse "$P/nothere.exr" "$P/seed1.exr" "$P/nothere.exr" -o "$OUT"      # missing file
refuse "--exposure" "$P/seed1.exr" "$P/seed2.exr" -o "$OUT" --png "$TMP/out/merge.png" --exposure nan
refuse "/nonexistent-dir" "$P/seed1.exr" "$P/seed2.exr" -o "$OUT" --png /nonexistent-dir/p.png
refuse "/nonexistent-dir" "$P/seed1.exr" -o /nonexistent-dir/merge.exr
refuse "no input" -o "$OUT"                                            # zero inputs: usage
refuse "-o" "$P/seed1.exr"                                             # no output
refuse "-o" "$P/seed1.exr" -o "$TMP/out/merge.png"                     # output not .exr
refuse "--bogus" "$P/seed1.exr" -o "$OUT" --bogus

# An existing output is kept whole when a later merge is refused.
merge_ok "$P/seed1.exr" -o "$OUT"
cp "$OUT" "$TMP/before.exr"
"$BIN" merge "$P/seed1.exr" "$P/dup1.exr" -o "$OUT" >/dev/null 2>&1
[ $? -eq 2 ] && cmp -s "$OUT" "$TMP/before.exr" && ok || bad "a refused merge changed the existing output"
ls -A "$TMP/out" | grep -q 'skinvdb-tmp' && bad "a refused merge left a temporary" || ok

# help documents the command.
"$BIN" help merge >"$TMP/stdout" 2>&1 && grep -q -- '--exposure' "$TMP/stdout" && ok || bad "help merge"

skin_summary
