#!/usr/bin/env bash
# The main job on the bundled head: LUT, inversion, voxelize, render in voxel and UV mode,
# compare, figures. Installs what is missing, builds (Release), writes everything under out/.
#   tools/demo.sh     SKIN_DEMO_SPP: spp of the homogeneous and voxel head renders (default 32);
#                     SKIN_DEMO_UV_SPP: of the uv render, the slow reference mode (default 4)
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
bash tools/build.sh release
BIN=build/skinvdb
SPP="${SKIN_DEMO_SPP:-32}"
UV_SPP="${SKIN_DEMO_UV_SPP:-4}"
mkdir -p out

echo "== bio: optical coefficients of a fair skin (Cm 0.02, blend 0.5, Ch 0.025)"
$BIN bio --melanin 0.02 --blend 0.5 --hemoglobin 0.025
$BIN bio --melanin 0.02 --blend 0.5 --hemoglobin 0.025 --json > out/bio.json

echo "== slab: diffuse reflectance of that skin (MCML-style two-layer slab)"
$BIN slab --melanin 0.02 --blend 0.5 --hemoglobin 0.025 --paths 200000 --json > out/slab.json

echo "== lut build: the default 81 x 13 x 81 table of slab reflectance (white Monte Carlo, sqrt spacing on Cm and Ch)"
# Reused when a default table from this version is already there (delete out/skin.lut to rebuild).
if [ -f out/skin.lut ] && $BIN lut info out/skin.lut --json 2>/dev/null |
    python3 -c "import json, sys; d = json.load(sys.stdin); sys.exit(0 if d['version'] == '$($BIN --version | cut -d' ' -f2)' and d['entries'] == 85293 and d['axes']['melanin']['spacing'] == 'sqrt' else 1)"; then
  echo "out/skin.lut: reused"
else
  $BIN lut build -o out/skin.lut
fi
$BIN lut info out/skin.lut

echo "== lut invert: melanin, blend and hemoglobin per texel from the head's albedo"
$BIN lut invert --lut out/skin.lut scenes/head/albedo.jpg -o out/head_coef.exr --residual out/head_residual.exr
echo "== lut forward: the albedo decoded back from those maps (a round trip)"
$BIN lut forward --lut out/skin.lut out/head_coef.exr -o out/head_decoded.png

echo "== voxelize: the head's epidermis shell and dermis band into sparse grids (straight from the albedo)"
$BIN voxelize --mesh scenes/head/head.obj --albedo scenes/head/albedo.jpg --lut out/skin.lut --unit-mm 48 -o out/head.vdb
$BIN info out/head.nvdb

echo "== render: the head, homogeneous skin, studio environment"
$BIN render scenes/head_homogeneous.json -o out/head_homogeneous.exr --spp "$SPP"
echo "== render: the head in voxel mode (the grids above)"
$BIN render scenes/head_voxel.json -o out/head_voxel.exr --spp "$SPP"
echo "== render: the head in uv mode (the paper's Eq. 8: the texture through the mesh UVs per lookup)"
$BIN render scenes/head_uv.json -o out/head_uv.exr --spp "$UV_SPP"

echo "== compare-modes: voxel vs uv at equal spp and equal time, against a voxel reference (compare's metrics,"
echo "   signed difference, heat map, convergence plot)"
$BIN compare-modes scenes/head_voxel.json --modes voxel,uv --spp "${SKIN_DEMO_COMPARE_SPP:-2}" \
  --reference-spp "${SKIN_DEMO_COMPARE_REFERENCE_SPP:-8}" -o out/compare_head
echo "report: out/compare_head/report.html"

echo "== render: a skin sphere under a sky and a sun"
$BIN render scenes/sphere.json -o out/sphere.exr --spp 64

echo "== figures: the paper's Figs. 5-7 (quick settings; tools/figures.sh for the full ones)"
bash tools/figures.sh --bin "$BIN" --size 64 --spp 8 --out out/figures
echo "== figures: Figs. 8-10 (maps, decoded albedo and its CIEDE2000, the edits rendered)"
bash tools/figures_skin.sh --bin "$BIN" --lut out/skin.lut --out out/figures --size 160 --spp 32


echo "== done: outputs in out/"
ls -l out out/figures
