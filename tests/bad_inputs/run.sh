#!/usr/bin/env bash
# The bad-input corpus (issue 8): every broken file in tests/bad_inputs/ (and the broken
# grids and tables made here from good ones) through every subcommand that reads that kind
# of file. Each run must exit 2 with exactly one stderr line "skinvdb: error: ..." that
# names the broken file, print nothing on stdout and leave no output file or temporary —
# and, in the sanitizer build, no sanitizer report (which would change the exit code).
# A few files are odd rather than broken (a 1×1 texture, a grey PNG): they may also be
# accepted, but never crash.
# Usage: run.sh path/to/skinvdb
set -u
BIN="$1"
HERE="$(cd "$(dirname "$0")" && pwd)"
. "$HERE/../cli/lib.sh"
skin_test_init bad_inputs out
OUT="$TMP/out"

# refuse FILE ARGS...: skinvdb ARGS must reject FILE cleanly: exit 2, one error line naming
# FILE; other lines may only be our own notes (a repair stated before the error), never a
# library's output; nothing on stdout, nothing left in $OUT (outputs or temporaries).
refuse() {
  local file="$1"; shift
  skin_refuse --notes --names "$(basename "$file")" --clean "$OUT" -- "$@"
}

# tolerate FILE ARGS...: either accepted (exit 0) or refused cleanly; never a crash.
tolerate() {
  local file="$1"; shift
  "$BIN" "$@" >"$TMP/stdout" 2>"$TMP/stderr" </dev/null
  local rc=$?
  if [ "$rc" -eq 0 ]; then rm -rf "${OUT:?}"/* "$OUT"/.??* 2>/dev/null; ok; return; fi
  refuse "$file" "$@"
}


have() { "$BIN" help "$1" >/dev/null 2>&1; }

# ------------------------------------------------------------ good inputs to pair with
GOOD="$TMP/good"
mkdir -p "$GOOD"
skin_cube_obj >"$GOOD/cube.obj"
oiiotool --pattern constant:color=0.1,0.5,0.02 8x8 3 --chnames melanin,blend,hemoglobin -d float -o "$GOOD/coef.exr"
oiiotool --pattern constant:color=0.7,0.5,0.4 8x8 3 -d uint8 -o "$GOOD/albedo.png"
VOX=(--voxel-mm 0.25 --dermis-depth-mm 0.5)
"$BIN" voxelize --mesh "$GOOD/cube.obj" --coefficients "$GOOD/coef.exr" "${VOX[@]}" -o "$GOOD/cube.vdb" 2>/dev/null ||
  bad "voxelize of the good cube failed"
"$BIN" render "$HERE/../../scenes/sphere.json" --spp 1 --crop 0,0,8,8 -o "$GOOD/render.exr" 2>/dev/null ||
  bad "render of the good sphere failed"
LUT=""
if have lut; then
  if "$BIN" lut build --melanin-bins 3 --blend-bins 2 --hemoglobin-bins 3 --paths 2000 -o "$GOOD/small.lut" \
      >/dev/null 2>&1; then
    LUT="$GOOD/small.lut"
  else
    bad "lut build of a small table failed"
  fi
fi

# scene FILE_KEY_JSON: a minimal scene around one object description (absolute paths).
scene() {
  printf '{"camera": {"from": [0.5, 0.5, 4], "to": [0.5, 0.5, 0.5], "resolution": [8, 8]},\n'
  printf ' "lights": [{"type": "background", "radiance": [1, 1, 1]}],\n'
  printf ' "integrator": {"spp": 1}, "objects": [%s]}\n' "$1"
}

# ------------------------------------------------------------ meshes
for f in "$HERE"/mesh/*; do
  refuse "$f" voxelize --mesh "$f" --coefficients "$GOOD/coef.exr" "${VOX[@]}" -o "$OUT/v.vdb"
  scene "{\"type\": \"skin\", \"mesh\": \"$f\"}" >"$TMP/mesh_scene.json"
  refuse "$f" render "$TMP/mesh_scene.json" -o "$OUT/r.exr"
  scene "{\"type\": \"diffuse\", \"mesh\": \"$f\", \"albedo\": [0.5, 0.5, 0.5]}" >"$TMP/mesh_scene.json"
  case "$(basename "$f")" in
    open.obj | truncated.obj | no_uvs.obj | bad_index.obj | zero_area.obj | comments_only.obj) ;;
      # fine (or the same refusal as above) for a context surface: open, no UVs needed
    *) refuse "$f" render "$TMP/mesh_scene.json" -o "$OUT/r.exr" ;;
  esac
done

# ------------------------------------------------------------ textures
# Broken as coefficient textures only (valid images otherwise):
coefficient_only=" wrong_channels.exr out_of_range.exr missing_hemoglobin.exr "
# Odd, not broken: may be accepted.
odd=" one_by_one.png one_by_one.exr grey.png "
for f in "$HERE"/texture/*; do
  name="$(basename "$f")"
  use=refuse
  case "$odd" in *" $name "*) use=tolerate ;; esac
  $use "$f" voxelize --mesh "$GOOD/cube.obj" --coefficients "$f" "${VOX[@]}" -o "$OUT/v.vdb"
  if have edit; then $use "$f" edit "$f" --tan 2 -o "$OUT/e.exr"; fi
  if [ -n "$LUT" ]; then $use "$f" lut forward --lut "$LUT" "$f" -o "$OUT/a.png"; fi
  case "$coefficient_only" in *" $name "*) continue ;; esac
  # info describes what is there (NaN texels are counted, not refused)
  case "$name" in nan_texel.exr) tolerate "$f" info "$f" ;; *) $use "$f" info "$f" ;; esac
  $use "$f" compare "$GOOD/render.exr" "$f"
  scene "{\"type\": \"skin\", \"box\": {\"min\": [0, 0, 0], \"max\": [1, 1, 1]}, \"normal_map\": \"$f\"}" >"$TMP/nm.json"
  $use "$f" render "$TMP/nm.json" -o "$OUT/r.exr"
  # as an environment map and as a partial render only where the file itself is broken
  case "$name" in
    truncated.* | bitflip.* | text_file.* | empty.*)
      printf '{"camera": {"from": [0, 0, 4], "to": [0, 0, 0], "resolution": [8, 8]}, "lights": [{"type": "environment", "file": "%s"}]}\n' "$f" >"$TMP/env.json"
      $use "$f" render "$TMP/env.json" -o "$OUT/r.exr"
      $use "$f" merge "$f" "$GOOD/render.exr" -o "$OUT/m.exr" ;;
  esac
  if [ -n "$LUT" ]; then $use "$f" lut invert --lut "$LUT" "$f" -o "$OUT/c.exr"; fi
done

# ------------------------------------------------------------ scenes
for f in "$HERE"/scene/*; do
  refuse "$f" render "$f" -o "$OUT/r.exr"
  if have compare-modes; then refuse "$f" compare-modes "$f" --spp 1 -o "$OUT/cm"; fi
done

# ------------------------------------------------------------ grids: truncated and corrupted copies
# corrupt SRC DST OFFSET: DST is SRC with the byte at OFFSET inverted.
corrupt() {
  cp "$1" "$2"
  printf "$(printf '\\%03o' $(( $(od -An -tu1 -j "$3" -N1 "$1") ^ 255 )))" |
    dd of="$2" bs=1 seek="$3" conv=notrunc status=none
}
BROKEN="$TMP/broken"
mkdir -p "$BROKEN"
if [ -f "$GOOD/cube.nvdb" ]; then
  size=$(stat -c %s "$GOOD/cube.nvdb")
  head -c $((size / 2)) "$GOOD/cube.nvdb" >"$BROKEN/half.nvdb"
  head -c 100 "$GOOD/cube.nvdb" >"$BROKEN/header.nvdb"
  : >"$BROKEN/empty.nvdb"
  corrupt "$GOOD/cube.nvdb" "$BROKEN/magic.nvdb" 2
  corrupt "$GOOD/cube.nvdb" "$BROKEN/version.nvdb" 11   # the major version
  corrupt "$GOOD/cube.nvdb" "$BROKEN/record.nvdb" 40   # the first grid's record (voxel count)
  corrupt "$GOOD/cube.nvdb" "$BROKEN/tree.nvdb" 1000   # inside the first grid's header / tree
  size=$(stat -c %s "$GOOD/cube.vdb")
  head -c $((size / 2)) "$GOOD/cube.vdb" >"$BROKEN/half.vdb"
  head -c 60 "$GOOD/cube.vdb" >"$BROKEN/header.vdb"
  corrupt "$GOOD/cube.vdb" "$BROKEN/magic.vdb" 1
  cp "$GOOD/albedo.png" "$BROKEN/image_named.nvdb"
fi
for f in "$BROKEN"/*.nvdb "$BROKEN"/*.vdb; do
  [ -e "$f" ] || continue
  refuse "$f" info "$f"
  if have edit; then refuse "$f" edit "$f" --tan 2 -o "$OUT/e.vdb"; fi
  case "$f" in
    *.nvdb)
      scene "{\"type\": \"skin\", \"mesh\": \"$GOOD/cube.obj\", \"mode\": \"voxel\", \"volume\": \"$f\"}" >"$TMP/vox.json"
      refuse "$f" render "$TMP/vox.json" -o "$OUT/r.exr" ;;
  esac
done

# ------------------------------------------------------------ lookup tables
if [ -n "$LUT" ]; then
    size=$(stat -c %s "$GOOD/small.lut")
    head -c $((size / 2)) "$GOOD/small.lut" >"$BROKEN/half.lut"
    head -c 16 "$GOOD/small.lut" >"$BROKEN/header.lut"
    : >"$BROKEN/empty.lut"
    corrupt "$GOOD/small.lut" "$BROKEN/magic.lut" 1
    corrupt "$GOOD/small.lut" "$BROKEN/version.lut" 8
    corrupt "$GOOD/small.lut" "$BROKEN/payload.lut" $((size - 8))
    cp "$GOOD/cube.nvdb" "$BROKEN/grid_named.lut"
    for f in "$BROKEN"/*.lut; do
      refuse "$f" lut info "$f"
      # `info` picks the format by magic number: a grid named .lut is described as a grid
      case "$f" in *grid_named.lut) tolerate "$f" info "$f" ;; *) refuse "$f" info "$f" ;; esac
      refuse "$f" lut invert --lut "$f" "$GOOD/albedo.png" -o "$OUT/c.exr"
      refuse "$f" lut forward --lut "$f" "$GOOD/coef.exr" -o "$OUT/a.png"
      refuse "$f" voxelize --mesh "$GOOD/cube.obj" --albedo "$GOOD/albedo.png" --lut "$f" "${VOX[@]}" -o "$OUT/v.vdb"
    done
else
  echo "note: no 'lut' subcommand in this build: the .lut cases are skipped" >&2
fi

skin_summary
