#!/usr/bin/env bash
# The fuzz corpora through the `skinvdb` binary itself (issue 18): the files of
# tests/fuzz/corpus/<target>/ (and the generated NanoVDB seeds) given to the subcommands
# that read that kind of file, as a user would (all of them; for images see below). Each run must either succeed (exit 0) or
# refuse cleanly: exit 2 with exactly one "skinvdb: error: ..." line (other lines only
# skinvdb's own notes and progress, which a loaded machine shows after a second) and nothing
# on stdout. Any other exit (a crash; in the sanitizer
# build, an AddressSanitizer or UBSan report, which exits 1; a leak; a hang past 60 s) or a
# sanitizer line on stderr fails — so a refusal that follows a memory error fails too.
# Usage: cli_corpus.sh path/to/skinvdb TARGET [path/to/make_nvdb]
set -u
BIN="$1"
TARGET="$2"
MAKE_NVDB="${3:-}"
HERE="$(cd "$(dirname "$0")" && pwd)"
CORPUS="$HERE/corpus/$TARGET"
. "$HERE/../cli/lib.sh"
skin_test_init "fuzz_cli_$TARGET" out in good
OUT="$TMP/out"
GOOD="$TMP/good"

# run FILE ARGS...: `skinvdb ARGS` (which reads FILE) exits 0, or 2 with one error line.
run() {
  local file="$1"; shift
  timeout 60 "$BIN" "$@" >"$TMP/stdout" 2>"$TMP/stderr" </dev/null
  local rc=$? why=""
  local errors; errors=$(grep -c '^skinvdb: error: ' "$TMP/stderr")
  if grep -qE 'Sanitizer|runtime error:|SUMMARY: ' "$TMP/stderr"; then why="sanitizer report (exit $rc)"
  elif [ "$rc" -eq 0 ]; then why=""
  elif [ "$rc" -ne 2 ]; then why="exit $rc"
  elif [ "$errors" -ne 1 ]; then why="$errors error lines, expected 1"
  elif grep -qvE '^(skinvdb|[a-z -]+): ' "$TMP/stderr"; then why="stray stderr lines" # skinvdb's notes and progress only
  elif [ -s "$TMP/stdout" ]; then why="wrote to stdout on error"
  fi
  rm -rf "${OUT:?}"/* 2>/dev/null
  if [ -z "$why" ]; then ok; return 0; fi
  bad "$TARGET/$(basename "$file"): skinvdb $*: $why: $(head -c 600 "$TMP/stderr")"
}

# payload FILE SUFFIX...: FILE without its first byte, which picks the suffix (as the fuzz
# targets do: byte % number of suffixes), written to $TMP/in/; prints the new path.
payload() {
  local file="$1"; shift
  local suffixes=("$@")
  local first; first=$(od -An -tu1 -N1 "$file" | tr -d ' ')
  local suffix="${suffixes[$(( ${first:-0} % ${#suffixes[@]} ))]}"
  local dst="$TMP/in/$(basename "$file")$suffix"
  tail -c +2 "$file" >"$dst"
  echo "$dst"
}

# scene OBJECT_JSON [LIGHT_JSON]: a minimal 4×4 scene around one object (absolute paths).
BACKGROUND='{"type": "background", "radiance": [1, 1, 1]}'
scene() {
  local light="${2:-$BACKGROUND}"
  printf '{"camera": {"from": [0.5, 0.5, 4], "to": [0.5, 0.5, 0.5], "resolution": [4, 4]},\n'
  printf ' "lights": [%s], "integrator": {"spp": 1}, "objects": [%s]}\n' "$light" "$1"
}
RENDER=(--spp 1 --crop 0,0,1,1 --threads 1 --no-png -o "$OUT/r.exr")

# ------------------------------------------------------------ good files to pair with
skin_cube_obj >"$GOOD/cube.obj"
need_coef() {
  [ -f "$GOOD/coef.exr" ] && return
  cp "$HERE/corpus/exr/coef5" "$GOOD/coef.exr"
}
need_nvdb() {
  [ -f "$GOOD/cube.nvdb" ] && return
  need_coef
  "$BIN" voxelize --mesh "$GOOD/cube.obj" --coefficients "$GOOD/coef.exr" --voxel-mm 0.5 --dermis-depth-mm 0.5 \
    -o "$GOOD/cube.vdb" >/dev/null 2>&1 || bad "voxelize of the good cube failed"
}

# Every file, except that the image kinds (each run pays OpenImageIO's 0.25 s start-up, about
# 1 s under the sanitizers) give the binary their named seeds and regress_* inputs and 16 of
# the merged campaign finds, .vdb files and .mtl files (a run each) 8,
# and meshes (750 finds, two runs each) 48 — every k-th find by name from an offset that
# rotates with the source tree (its git tree hash, mod k): a given tree always runs the
# same files, so a failure reproduces, and k trees in turn run every find.
# fuzz_replay_<target> reads all of them in-process on every run.
# SKIN_FUZZ_CLI_ALL=1: every file; SKIN_FUZZ_CLI_OFFSET=n: that offset.
files=()
found=()
for f in "$CORPUS"/*; do
  [ -f "$f" ] || continue
  if [[ "$(basename "$f")" =~ ^[0-9a-f]{40}$ ]]; then found+=("$f"); else files+=("$f"); fi
done
stride=1
case "$TARGET" in
  image | exr | envmap) [ "${SKIN_FUZZ_CLI_ALL:-0}" = 1 ] || stride=$(( (${#found[@]} + 15) / 16 )) ;;
  vdb | mtl) [ "${SKIN_FUZZ_CLI_ALL:-0}" = 1 ] || stride=$(( (${#found[@]} + 7) / 8 )) ;;
  mesh) [ "${SKIN_FUZZ_CLI_ALL:-0}" = 1 ] || stride=$(( (${#found[@]} + 47) / 48 )) ;;
esac
[ "$stride" -ge 1 ] || stride=1
offset="${SKIN_FUZZ_CLI_OFFSET:-}"
if [ -z "$offset" ]; then
  tree=$(git -C "$HERE" rev-parse 'HEAD^{tree}' 2>/dev/null || echo 0)
  offset=$(( 16#${tree:0:7} ))
fi
offset=$(( offset % stride ))
[ "$stride" -gt 1 ] && echo "fuzz_cli_$TARGET: 1 in $stride of ${#found[@]} finds, from number $offset (SKIN_FUZZ_CLI_OFFSET)"
for ((j = offset; j < ${#found[@]}; j += stride)); do files+=("${found[$j]}"); done
if [ "$TARGET" = nvdb ] && [ -n "$MAKE_NVDB" ]; then
  mkdir -p "$TMP/seeds"
  "$MAKE_NVDB" "$TMP/seeds" >/dev/null || bad "make_nvdb failed"
  for f in "$TMP/seeds"/*; do [ -f "$f" ] && files+=("$f"); done
fi
[ ${#files[@]} -gt 0 ] || bad "no corpus files in $CORPUS"

# Where a kind of file has several readers and each run is dear (images: OpenImageIO's 0.25 s
# start-up; .vdb), the files take them in turn: every file once, every reader a share.
k=0
for f in "${files[@]}"; do
  k=$((k + 1))
  case "$TARGET" in
    scene)
      run "$f" render "$f" "${RENDER[@]}" ;;
    mesh)
      m=$(payload "$f" .obj .ply .off)
      scene "{\"type\": \"skin\", \"mesh\": \"$m\"}" >"$TMP/scene.json"
      run "$f" render "$TMP/scene.json" "${RENDER[@]}"
      need_coef
      run "$f" voxelize --mesh "$m" --coefficients "$GOOD/coef.exr" --voxel-mm 0.5 --dermis-depth-mm 0.5 \
        -o "$OUT/v.vdb" ;;
    mtl)
      cp "$f" "$TMP/in/cube.mtl"
      { echo "mtllib cube.mtl"; echo "usemtl skin"; skin_cube_obj; } >"$TMP/in/cube.obj"
      scene "{\"type\": \"skin\", \"mesh\": \"$TMP/in/cube.obj\"}" >"$TMP/scene.json"
      run "$f" render "$TMP/scene.json" "${RENDER[@]}" ;;
    nvdb)
      run "$f" info "$f"
      cp "$f" "$TMP/in/grid.nvdb"
      scene "{\"type\": \"skin\", \"mesh\": \"$GOOD/cube.obj\", \"mode\": \"voxel\", \"volume\": \"$TMP/in/grid.nvdb\"}" \
        >"$TMP/scene.json"
      run "$f" render "$TMP/scene.json" "${RENDER[@]}" ;;
    image)
      i=$(payload "$f" .png .exr .jpg)
      case $((k % 2)) in
        0) run "$f" info "$i" ;;
        1) run "$f" edit "$i" --tan 2 -o "$OUT/e.exr" ;;
      esac ;;
    exr)
      cp "$f" "$TMP/in/coef.exr"
      case $((k % 3)) in
        0) run "$f" info "$TMP/in/coef.exr" ;;
        1) run "$f" edit "$TMP/in/coef.exr" --tan 2 -o "$OUT/e.exr" ;;
        2) run "$f" merge "$TMP/in/coef.exr" "$TMP/in/coef.exr" -o "$OUT/m.exr" ;;
      esac ;;
    envmap)
      e=$(payload "$f" .exr .hdr .png)
      scene "{\"type\": \"diffuse\", \"box\": {\"min\": [0, 0, 0], \"max\": [1, 1, 1]}, \"albedo\": [0.5, 0.5, 0.5]}" \
        "{\"type\": \"environment\", \"file\": \"$e\"}" >"$TMP/scene.json"
      run "$f" render "$TMP/scene.json" "${RENDER[@]}" ;;
    lut)
      run "$f" lut info "$f"
      run "$f" info "$f" ;;
    vdb) # both readers pass the same walk of the file first: each file takes one, in turn
      cp "$f" "$TMP/in/grids.vdb"
      case $((k % 2)) in
        0) run "$f" info "$TMP/in/grids.vdb" ;;
        1) run "$f" edit "$TMP/in/grids.vdb" --tan 2 -o "$OUT/e.vdb" ;;
      esac ;;
    sidecar)
      need_nvdb
      cp "$GOOD/cube.nvdb" "$TMP/in/grids.nvdb"
      cp "$f" "$TMP/in/grids.nvdb.json"
      run "$f" info "$TMP/in/grids.nvdb" ;;
    mlp)
      if [ ! -f "$GOOD/small.lut" ]; then
        skin_require oiiotool || break
        "$BIN" lut build --melanin-bins 3 --blend-bins 2 --hemoglobin-bins 3 --paths 2000 -o "$GOOD/small.lut" \
          >/dev/null 2>&1 || bad "lut build of a small table failed"
        oiiotool --pattern constant:color=0.7,0.5,0.4 2x2 3 -d uint8 -o "$GOOD/albedo.png" || bad "oiiotool failed"
      fi
      run "$f" lut invert --lut "$GOOD/small.lut" --method mlp --mlp "$f" "$GOOD/albedo.png" -o "$OUT/c.exr" ;;
    *)
      bad "unknown target $TARGET"; break ;;
  esac
done

skin_summary
