#!/usr/bin/env bash
# skinvdb voxelize / info from the command line: the three outputs, their interop with
# OpenVDB's vdb_print and NanoVDB's nanovdb_print / nanovdb_validate (libopenvdb-tools,
# libnanovdb-tools; without them those checks are skipped — the test reports "Skipped" —
# and under CI=true they fail), --json summaries, and the
# error convention (exit 2, one line, no output files) for bad meshes and textures.
# Usage: test_voxelize_cli.sh path/to/skinvdb   (SKIN_SOURCE_DIR: the checkout, for the head)
set -u
BIN="$1"
SRC="${SKIN_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}"
. "$(dirname "$0")/../cli/lib.sh"
skin_test_init voxelize_cli

# expect_error CODE FRAGMENT -- ARGS...: exit CODE, one error line containing FRAGMENT,
# empty stdout, no .vdb/.nvdb/.json/temporary left in $TMP/out.
expect_error() {
  local code="$1" fragment="$2"; shift 2
  [ "$1" = "--" ] && shift
  skin_refuse --code "$code" --grep "$fragment" --clean "$TMP/out" -- "$@"
}

mkdir -p "$TMP/out"
# A unit cube with UVs (each face maps the unit square), and the same cube without its top.
skin_cube_obj >"$TMP/cube.obj"
skin_cube_obj open >"$TMP/open.obj"
grep -v '^vt\|^f' "$TMP/cube.obj" >"$TMP/nouv.obj"
echo "f 1 4 3 2" >>"$TMP/nouv.obj"

have_oiiotool=1
skin_require oiiotool || have_oiiotool=0
if [ $have_oiiotool -eq 1 ]; then
  oiiotool --pattern constant:color=0.05,0.5,0.03 64x64 3 --chnames melanin,blend,hemoglobin -d float -o "$TMP/coef.exr"
  oiiotool --pattern constant:color=0.05,1.5,0.03 8x8 3 --chnames melanin,blend,hemoglobin -d float -o "$TMP/bad.exr"
  oiiotool --pattern constant:color=0.05,0.5 8x8 2 --chnames melanin,blend -d float -o "$TMP/two.exr"
fi

CUBE=(voxelize --mesh "$TMP/cube.obj" --coefficients "$TMP/coef.exr" --unit-mm 10 --voxel-mm 0.5)

if [ $have_oiiotool -eq 1 ]; then
  # ------------------------------------------------------------ a good run
  if "$BIN" "${CUBE[@]}" -o "$TMP/good/cube.vdb" --json >"$TMP/summary.json" 2>"$TMP/stderr"; then
    bad "voxelize into a missing directory succeeded"
  else ok; fi
  mkdir -p "$TMP/good"
  if "$BIN" "${CUBE[@]}" -o "$TMP/good/cube.vdb" --json >"$TMP/summary.json" 2>"$TMP/stderr"; then ok; else bad "voxelize cube: $(cat "$TMP/stderr")"; fi
  for f in cube.vdb cube.nvdb cube.nvdb.json; do [ -s "$TMP/good/$f" ] && ok || bad "missing $f"; done
  python3 - "$TMP/summary.json" <<'PY' && ok || bad "voxelize --json summary wrong"
import json, sys
d = json.load(open(sys.argv[1]))
names = [g["name"] for g in d["grids"]]
assert names == ["sdf", "melanin", "blend", "hemoglobin"], names
assert all(g["active_voxels"] > 0 and g["vdb_bytes"] > 0 and g["nvdb_bytes"] > 0 for g in d["grids"])
assert abs(d["voxel_mm"] - 0.5) < 1e-12 and abs(d["voxel_size"] - 0.05) < 1e-12 and abs(d["dermis_voxel_mm"] - 1.0) < 1e-12
assert set(d["stage_seconds"]) == {"load", "shell", "sample_shell", "dermis", "sample_dermis", "write_vdb", "write_nvdb"}
mel = d["grids"][1]
assert abs(mel["min"] - 0.05) < 1e-6 and abs(mel["max"] - 0.05) < 1e-6 and abs(mel["background"] - 0.05) < 1e-6
assert d["vdb_file_bytes"] > 0 and d["nvdb_file_bytes"] > 0 and d["peak_rss_mib"] > 0
PY
  # A plain-text run prints the summary; the texel-footprint default is stated on stderr.
  "$BIN" voxelize --mesh "$TMP/cube.obj" --coefficients "$TMP/coef.exr" --unit-mm 10 -o "$TMP/good/auto.vdb" >"$TMP/stdout" 2>"$TMP/stderr" && ok || bad "default voxel run: $(cat "$TMP/stderr")"
  grep -q "texel footprint" "$TMP/stderr" && ok || bad "default voxel size not stated: $(cat "$TMP/stderr")"
  grep -q "active voxels" "$TMP/stdout" && ok || bad "no text summary"

  # ------------------------------------------------------------ interop with the OpenVDB tools
  if skin_require vdb_print; then
    vdb_print "$TMP/good/cube.vdb" >"$TMP/vdb_print" 2>&1 && ok || bad "vdb_print failed: $(cat "$TMP/vdb_print")"
    for g in sdf melanin blend hemoglobin; do grep -q "^$g " "$TMP/vdb_print" && ok || bad "vdb_print lacks $g: $(cat "$TMP/vdb_print")"; done
  fi
  if skin_require nanovdb_print nanovdb_validate; then
    nanovdb_print "$TMP/good/cube.nvdb" >"$TMP/nanovdb_print" 2>&1 && ok || bad "nanovdb_print failed: $(cat "$TMP/nanovdb_print")"
    for g in sdf melanin blend hemoglobin; do grep -q " $g " "$TMP/nanovdb_print" && ok || bad "nanovdb_print lacks $g: $(cat "$TMP/nanovdb_print")"; done
    nanovdb_validate "$TMP/good/cube.nvdb" >"$TMP/validate" 2>&1 && ok || bad "nanovdb_validate: $(cat "$TMP/validate")"
  fi

  # ------------------------------------------------------------ info
  "$BIN" info "$TMP/good/cube.vdb" --json >"$TMP/info_vdb.json" 2>"$TMP/stderr" && ok || bad "info vdb: $(cat "$TMP/stderr")"
  "$BIN" info "$TMP/good/cube.nvdb" --json >"$TMP/info_nvdb.json" 2>"$TMP/stderr" && ok || bad "info nvdb: $(cat "$TMP/stderr")"
  "$BIN" info "$TMP/coef.exr" --json >"$TMP/info_exr.json" 2>"$TMP/stderr" && ok || bad "info exr: $(cat "$TMP/stderr")"
  "$BIN" info "$TMP/good/cube.nvdb" >"$TMP/stdout" 2>&1 && grep -q "grid 'sdf': float, level set" "$TMP/stdout" && ok || bad "info text: $(cat "$TMP/stdout")"
  python3 - "$TMP/info_vdb.json" "$TMP/info_nvdb.json" "$TMP/info_exr.json" "$TMP/summary.json" <<'PY' && ok || bad "info --json wrong"
import json, sys
vdb, nvdb, exr, summary = (json.load(open(p)) for p in sys.argv[1:5])
counts = {g["name"]: g["active_voxels"] for g in summary["grids"]}
for d, fmt in ((vdb, "vdb"), (nvdb, "nvdb")):
    assert d["format"] == fmt
    got = {g["name"]: g["active_voxels"] for g in d["grids"]}
    assert got == counts, (fmt, got, counts)
    sdf = [g for g in d["grids"] if g["name"] == "sdf"][0]
    assert sdf["class"] == "level set" and abs(sdf["voxel_size"][0] - 0.05) < 1e-9
    assert sdf["background"] > 0 and sdf["min"] < 0 < sdf["max"]
for key in ("unit_mm", "thickness_mm", "dermis_depth_mm", "voxel_mm", "dermis_voxel_mm", "mesh", "coefficients", "skinvdb_version"):
    assert key in vdb["metadata"], key
    assert key in nvdb["metadata"], key
assert vdb["metadata"]["unit_mm"] == 10 and nvdb["metadata"]["unit_mm"] == 10
assert nvdb["sidecar"].endswith("cube.nvdb.json")
assert exr["width"] == 64 and exr["coefficient_texture"] is True
assert {c["name"] for c in exr["channels"]} == {"melanin", "blend", "hemoglobin"}
PY
  head -c 1000 "$TMP/good/cube.nvdb" >"$TMP/truncated.nvdb"
  expect_error 2 "truncated" -- info "$TMP/truncated.nvdb"
  cp "$TMP/good/cube.nvdb.json" "$TMP/garbage.bin"
  expect_error 2 "not a .vdb, .nvdb or .exr" -- info "$TMP/garbage.bin"

  # ------------------------------------------------------------ the bundled head, coarse
  if [ -f "$SRC/scenes/head/head.obj" ]; then
    "$BIN" voxelize --mesh "$SRC/scenes/head/head.obj" --coefficients "$TMP/coef.exr" --unit-mm 48 --voxel-mm 2 \
      -o "$TMP/good/head.vdb" >/dev/null 2>"$TMP/stderr" && ok || bad "head: $(cat "$TMP/stderr")"
    if skin_require vdb_print; then
      [ "$(vdb_print "$TMP/good/head.vdb" | grep -c '^\(sdf\|melanin\|blend\|hemoglobin\) ')" -eq 4 ] && ok || bad "head: vdb_print grids"
    fi
  else
    skin_skip "the bundled head $SRC/scenes/head/head.obj is missing"
  fi

  # ------------------------------------------------------------ tattoo ink: edit --tattoo → voxelize → info, render
  oiiotool --pattern constant:color=0.2,0.4,0.8 64x64 3 -d uint8 -o "$TMP/ink.png"
  if "$BIN" edit "$TMP/coef.exr" -o "$TMP/coef_ink.exr" --tattoo "$TMP/ink.png" --ink-depth-mm 0.2,0.7 >/dev/null 2>"$TMP/stderr" &&
     "$BIN" "${CUBE[@]/$TMP\/coef.exr/$TMP/coef_ink.exr}" -o "$TMP/good/ink.vdb" --json >"$TMP/ink.json" 2>"$TMP/stderr" &&
     "$BIN" info "$TMP/good/ink.nvdb" --json >"$TMP/info_ink.json" 2>>"$TMP/stderr"; then ok; else bad "ink pipeline: $(cat "$TMP/stderr")"; fi
  python3 - "$TMP/ink.json" "$TMP/info_ink.json" <<'PY' && ok || bad "ink: voxelize/info --json wrong"
import json, sys
v, i = (json.load(open(p)) for p in sys.argv[1:3])
names = [g["name"] for g in v["grids"]]
assert names == ["sdf", "melanin", "blend", "ink_r", "ink_g", "ink_b", "hemoglobin"], names
assert v["ink"] is True and v["ink_depth_min_mm"] == 0.2 and v["ink_depth_max_mm"] == 0.7
assert abs(v["shell_band_voxels"][1] - (0.7 / 0.5 + 3)) < 1e-9
ink_b = [g for g in v["grids"] if g["name"] == "ink_b"][0]
assert ink_b["background"] == 0 and ink_b["max"] > 0
assert i["metadata"]["ink_depth_min_mm"] == 0.2 and i["metadata"]["ink_depth_max_mm"] == 0.7
PY
  cat >"$TMP/good/ink_scene.json" <<'JSON'
{"unit_mm": 10, "camera": {"from": [0.5, 0.5, 4], "to": [0.5, 0.5, 0.5], "resolution": [8, 8]},
 "lights": [{"type": "background", "radiance": [1, 1, 1]}],
 "objects": [{"type": "skin", "mesh": "../cube.obj", "mode": "voxel", "volume": "ink.nvdb"}],
 "integrator": {"spp": 2}}
JSON
  "$BIN" render "$TMP/good/ink_scene.json" -o "$TMP/good/ink.exr" >/dev/null 2>"$TMP/stderr" && ok || bad "ink render: $(cat "$TMP/stderr")"
  mv "$TMP/good/ink.nvdb.json" "$TMP/good/ink.sidecar"
  expect_error 2 "no ink depth band" -- render "$TMP/good/ink_scene.json" -o "$TMP/out/ink.exr"
  mv "$TMP/good/ink.sidecar" "$TMP/good/ink.nvdb.json"

  # ------------------------------------------------------------ bad input: exit 2, one line, nothing written
  expect_error 2 "not closed: 4 boundary edges" -- voxelize --mesh "$TMP/open.obj" --coefficients "$TMP/coef.exr" -o "$TMP/out/x.vdb"
  expect_error 2 "cannot repair" -- voxelize --mesh "$TMP/open.obj" --coefficients "$TMP/coef.exr" --voxel-mm 0.5 --repair -o "$TMP/out/x.vdb"
  expect_error 2 "no texture coordinates" -- voxelize --mesh "$TMP/nouv.obj" --coefficients "$TMP/coef.exr" -o "$TMP/out/x.vdb"
  expect_error 2 "64 of 64 texels of 'blend' are outside \[0, 1\]" -- voxelize --mesh "$TMP/cube.obj" --coefficients "$TMP/bad.exr" -o "$TMP/out/x.vdb"
  expect_error 2 "missing channel 'hemoglobin'" -- voxelize --mesh "$TMP/cube.obj" --coefficients "$TMP/two.exr" -o "$TMP/out/x.vdb"
  expect_error 2 "more than --max-memory-gb 0.001" -- "${CUBE[@]}" --max-memory-gb 0.001 -o "$TMP/out/x.vdb"
  expect_error 2 "none.obj: cannot open: No such file" -- voxelize --mesh "$TMP/none.obj" --coefficients "$TMP/coef.exr" -o "$TMP/out/x.vdb"
  expect_error 2 "either --thickness-mm or --thickness-map" -- "${CUBE[@]}" --thickness-mm 0.1 --thickness-map "$TMP/coef.exr" -o "$TMP/out/x.vdb"
  expect_error 2 "thickness" -- "${CUBE[@]}" --thickness-map "$TMP/coef.exr" -o "$TMP/out/x.vdb"
  expect_error 2 "ending in .vdb" -- "${CUBE[@]}" -o "$TMP/out/x.nvdb"
  expect_error 2 "--voxel-mm" -- "${CUBE[@]}" --voxel-mm -1 -o "$TMP/out/x.vdb"
fi
expect_error 2 "--mesh: required" -- voxelize --coefficients "$TMP/coef.exr" -o "$TMP/out/x.vdb"
expect_error 2 "-o: required" -- voxelize --mesh "$TMP/cube.obj" --coefficients "$TMP/coef.exr"
expect_error 2 "unknown option" -- voxelize --bogus
expect_error 2 "no such file" -- info "$TMP/none.vdb"
expect_error 2 "expected one file" -- info

# ------------------------------------------------------------ the .vdb walk before OpenVDB reads
# Files OpenVDB itself wrote (vdb_tool: zip, blosc with half floats, mask compression only,
# a vec3s grid, a stream without grid offsets, two grids, one translated) pass the walk
# and are read; corrupt sizes are refused in one line before OpenVDB allocates by them.
VDB="$SRC/tests/fuzz/corpus/vdb"
for f in zip_vdb:1 blosc_half_vdb:1 active_vdb:1 vec3s_half_vdb:1 stream_vdb:1 two_grids_vdb:2 tetra_vdb:4; do
  name="${f%%:*}" grids="${f##*:}"
  "$BIN" info "$VDB/$name" >"$TMP/stdout" 2>"$TMP/stderr" && grep -q "OpenVDB 10.0/224, $grids grid" "$TMP/stdout" && ok \
    || bad "info $name: $(cat "$TMP/stderr" "$TMP/stdout" | head -3)"
done
expect_error 2 "hemoglobin': a blosc chunk states 576460752307601408 bytes, 47839 are left" -- info "$VDB/regress_vdb_blosc_chunk_size_huge_2"
expect_error 2 "sdf': an uncompressed blosc chunk states 0 bytes where 40 belong" -- edit "$VDB/regress_vdb_blosc_chunk_size_huge" --tan 1 -o "$TMP/out/x.vdb"
head -c 9000 "$VDB/zip_vdb" >"$TMP/short.vdb"
expect_error 2 "short.vdb: grid 'sphere': truncated or corrupt: its offsets" -- info "$TMP/short.vdb"
python3 - "$VDB/zip_vdb" "$TMP/old.vdb" <<'PY'
import struct, sys
b = bytearray(open(sys.argv[1], "rb").read())
b[8:12] = struct.pack("<I", 221)  # the file format version
open(sys.argv[2], "wb").write(b)
PY
expect_error 2 "old.vdb: OpenVDB file format 221; skinvdb reads formats 222-224" -- info "$TMP/old.vdb"

skin_summary
