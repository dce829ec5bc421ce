#!/usr/bin/env bash
# skinvdb edit on voxelize's grids from the command line (include/skin/grid_edit.h): the
# three outputs and their --json summary, the history in `info`, a render of the edited
# .nvdb, and the refusals (exit 2, one line, no output file): the edits that need a
# texture's UV space, a .nvdb input, a non-.vdb output, a thickness below the sdf band,
# a broken .vdb. `help edit` documents the grid edits.
# Usage: test_edit_grid_cli.sh path/to/skinvdb   (needs oiiotool and python3: skipped without
# them, failed under CI)
set -u
BIN="$1"
. "$(dirname "$0")/../cli/lib.sh"
skin_test_init edit_grid_cli out
if ! skin_require oiiotool python3; then skin_summary; exit $?; fi

# refused FRAGMENT ARGS...: exit 2, one stderr line "skinvdb: error: ...FRAGMENT", nothing
# on stdout, nothing in $TMP/out.
refused() {
  local fragment="$1"; shift
  skin_refuse --names "$fragment" --clean "$TMP/out" -- "$@"
}

# A 2 mm box, faces as quads with the unit square's UVs, and a constant texture.
{
  printf 'v %s\n' "0 0 0" "2 0 0" "2 2 0" "0 2 0" "0 0 2" "2 0 2" "2 2 2" "0 2 2"
  printf 'vt %s\n' "0 0" "1 0" "1 1" "0 1"
  printf 'f %s\n' "1/1 4/4 3/3 2/2" "5/1 6/2 7/3 8/4" "1/1 2/2 6/3 5/4" "4/1 8/4 7/3 3/2" "1/1 5/2 8/3 4/4" \
    "2/1 3/2 7/3 6/4"
} >"$TMP/box.obj"
oiiotool --pattern constant:color=0.3,0.5,0.4 8x8 3 --chnames melanin,blend,hemoglobin -d float -o "$TMP/coef.exr"
oiiotool --pattern constant:color=0.5,0.5,0.5 8x8 3 -d uint8 -o "$TMP/mask.png"
if ! "$BIN" voxelize --mesh "$TMP/box.obj" --coefficients "$TMP/coef.exr" --voxel-mm 0.25 --dermis-depth-mm 0.8 \
    -o "$TMP/box.vdb" >/dev/null 2>"$TMP/stderr"; then
  bad "voxelize of the box failed: $(cat "$TMP/stderr")"
  echo "$passed passed, $failed failed"
  exit 1
fi

# ------------------------------------------------------------ a good edit
if "$BIN" edit "$TMP/box.vdb" -o "$TMP/out/tan.vdb" --tan 2 --flush 2 --oxygenation 0.6 --json \
    >"$TMP/edit.json" 2>"$TMP/stderr"; then ok; else bad "edit --tan 2 --flush 2 --oxygenation 0.6: $(cat "$TMP/stderr")"; fi
for f in tan.vdb tan.nvdb tan.nvdb.json; do
  if [ -f "$TMP/out/$f" ]; then ok; else bad "edit wrote no $f"; fi
done
if python3 - "$TMP/edit.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
e = {x["edit"]: x for x in s["edits"]}
assert [x["edit"] for x in s["edits"]] == ["tan", "flush", "oxygenation"], s["edits"]
assert e["tan"]["grid"] == "melanin" and e["tan"]["changed"] == e["tan"]["active_voxels"] > 0
assert abs(e["tan"]["background_after"] - 0.6) < 1e-6 and e["tan"]["clamped"] == 0
assert e["flush"]["grid"] == "hemoglobin" and abs(e["flush"]["background_after"] - 0.8) < 1e-6
assert e["oxygenation"]["created"] and e["oxygenation"]["background_before"] is None
assert s["edits_recorded"] == "tan 2; flush 2; oxygenation 0.6"
assert s["nvdb"].endswith("tan.nvdb") and s["sidecar_from_input"]
g = {x["name"]: x for x in s["grids"]}
assert abs(g["melanin"]["value_max"] - 0.6) < 1e-6 and abs(g["blend"]["value_max"] - 0.5) < 1e-6
PY
then ok; else bad "edit --json summary: $(cat "$TMP/edit.json")"; fi
if "$BIN" info "$TMP/out/tan.nvdb" 2>&1 | grep -q "skinvdb_edits = tan 2; flush 2; oxygenation 0.6"; then ok
else bad "info on the edited .nvdb does not show the history"; fi
if "$BIN" info "$TMP/out/tan.vdb" 2>&1 | grep -q "skinvdb_edits = tan 2; flush 2; oxygenation 0.6"; then ok
else bad "info on the edited .vdb does not show the history"; fi
# the renderer takes the edited grids
printf '{"camera": {"from": [1, 1, 6], "to": [1, 1, 1], "resolution": [8, 8]},
 "lights": [{"type": "background", "radiance": [1, 1, 1]}], "integrator": {"spp": 1},
 "objects": [{"type": "skin", "mesh": "%s", "mode": "voxel", "volume": "%s"}]}\n' \
  "$TMP/box.obj" "$TMP/out/tan.nvdb" >"$TMP/scene.json"
if "$BIN" render "$TMP/scene.json" -o "$TMP/render.exr" >/dev/null 2>"$TMP/stderr"; then ok
else bad "render of the edited grids: $(cat "$TMP/stderr")"; fi
# in place: the input may be the output
cp "$TMP/out/tan.vdb" "$TMP/again.vdb"
if "$BIN" edit "$TMP/again.vdb" -o "$TMP/again.vdb" --tan 0.5 >/dev/null 2>"$TMP/stderr" &&
    "$BIN" info "$TMP/again.vdb" | grep -q "skinvdb_edits = tan 2; flush 2; oxygenation 0.6; tan 0.5"; then ok
else bad "edit in place: $(cat "$TMP/stderr")"; fi
rm -rf "${TMP:?}"/out/*

# ------------------------------------------------------------ refusals
uv="needs a coefficient texture (edit coef.exr and re-run voxelize)"
refused "box.vdb: --freckles $uv" edit "$TMP/box.vdb" -o "$TMP/out/e.vdb" --freckles 10
refused "box.vdb: --vitiligo $uv" edit "$TMP/box.vdb" -o "$TMP/out/e.vdb" --vitiligo "$TMP/mask.png"
refused "box.vdb: --tattoo $uv" edit "$TMP/box.vdb" -o "$TMP/out/e.vdb" --tattoo "$TMP/mask.png"
refused "box.vdb: --flush-mask $uv" edit "$TMP/box.vdb" -o "$TMP/out/e.vdb" --flush 2 --flush-mask "$TMP/mask.png"
refused "box.vdb: --oxygenation-mask $uv" edit "$TMP/box.vdb" -o "$TMP/out/e.vdb" --oxygenation 0.5 \
  --oxygenation-mask "$TMP/mask.png"
refused "box.vdb: --thickness-map $uv" edit "$TMP/box.vdb" -o "$TMP/out/e.vdb" --thickness-map "$TMP/coef.exr"
refused "$uv" edit "$TMP/box.vdb" -o "$TMP/out/e.vdb" --tan 2 --freckles 5 --freckles-mask "$TMP/mask.png"
refused "edit the .vdb" edit "$TMP/box.nvdb" -o "$TMP/out/e.vdb" --tan 2
refused "a grid edit writes a .vdb" edit "$TMP/box.vdb" -o "$TMP/out/e.exr" --tan 2
refused "the output must be an .exr" edit "$TMP/coef.exr" -o "$TMP/out/e.vdb" --tan 2
refused "sdf band reaches" edit "$TMP/box.vdb" -o "$TMP/out/e.vdb" --thickness-mm 1.9
refused "--tan" edit "$TMP/box.vdb" -o "$TMP/out/e.vdb" --tan -1
head -c 300 "$TMP/box.vdb" >"$TMP/half.vdb"
refused "half.vdb" edit "$TMP/half.vdb" -o "$TMP/out/e.vdb" --tan 2
refused "nothere.vdb: no such file" edit "$TMP/nothere.vdb" -o "$TMP/out/e.vdb" --tan 2

# ------------------------------------------------------------ help
help="$("$BIN" help edit)"
for want in "skinvdb edit head.vdb -o head2.vdb" "Grids." "T + 2 voxels" "refused (exit 2)"; do
  if printf '%s' "$help" | grep -qF -- "$want"; then ok; else bad "help edit lacks '$want'"; fi
done

skin_summary
