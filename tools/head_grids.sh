#!/usr/bin/env bash
# The bundled head's table, coefficient texture and grids, as tools/demo.sh makes them:
# out/skin.lut, out/head_coef.exr, out/head.vdb (+ .nvdb, .nvdb.json), each made only when
# missing. Sourced by the benchmarks and tools/blender_skin_pair.sh with BIN set.
#   head_grids            make what is missing
head_grids() {
  if [ -f out/head.vdb ] && [ -f out/head.nvdb ] && [ -f out/head_coef.exr ] && [ -f out/skin.lut ]; then
    return 0
  fi
  echo "== the head's coefficients and grids (as tools/demo.sh makes them)"
  mkdir -p out
  [ -f out/skin.lut ] || "$BIN" lut build -o out/skin.lut
  "$BIN" lut invert --lut out/skin.lut scenes/head/albedo.jpg -o out/head_coef.exr
  "$BIN" voxelize --mesh scenes/head/head.obj --coefficients out/head_coef.exr --unit-mm 48 -o out/head.vdb
}
