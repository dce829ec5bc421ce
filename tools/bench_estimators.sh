#!/usr/bin/env bash
# The chromatic estimators against each other on the bundled head (a cheek crop), in
# homogeneous and voxel mode: for each of spectral, hero and per-channel at equal spp, the
# seconds, the relative MSE against a high-spp spectral reference (another seed), and the
# efficiency 1 / (relMSE × seconds) as a ratio to spectral tracking's, all measured in one
# run on this machine. Higher efficiency is better; 1.00 is spectral tracking.
#   tools/bench_estimators.sh [spp] [reference_spp]   (default 16, 256)
#   SKIN_BENCH_CROP=x0,y0,x1,y1 (default 140,90,200,150)   SKIN_BENCH_THREADS=N (default 2)
# Files land in out/bench/estimators/.
set -euo pipefail
cd "$(dirname "$0")/.."
spp="${1:-16}"
ref="${2:-256}"
crop="${SKIN_BENCH_CROP:-140,90,200,150}"
threads="${SKIN_BENCH_THREADS:-2}"
BIN=${SKIN_BIN:-build/skinvdb}
[ -x "$BIN" ] || bash tools/build.sh release >/dev/null
dir=out/bench/estimators
mkdir -p "$dir"
[ -s out/skin.lut ] || "$BIN" lut build -o out/skin.lut >/dev/null
[ -s out/head_coef.exr ] || "$BIN" lut invert --lut out/skin.lut scenes/head/albedo.jpg -o out/head_coef.exr >/dev/null
[ -s out/head.nvdb ] || "$BIN" voxelize --mesh scenes/head/head.obj --coefficients out/head_coef.exr --unit-mm 48 \
  -o out/head.vdb >/dev/null 2>&1

render() { # mode estimator spp seed out
  "$BIN" render scenes/head_voxel.json --mode "$1" --estimator "$2" --spp "$3" --seed "$4" --crop "$crop" \
    --threads "$threads" --no-png -o "$5" --json 2>/dev/null | sed -n 's/.*"seconds": *\([0-9.e+-]*\).*/\1/p'
}
relmse() { "$BIN" compare "$1" "$2" --json 2>/dev/null | sed -n 's/.*"relative_mse": *\([0-9.e+-]*\).*/\1/p'; }

printf '%-12s %-12s %9s %12s %12s\n' mode estimator seconds relMSE efficiency
for mode in homogeneous voxel; do
  render "$mode" spectral "$ref" 99 "$dir/${mode}_reference.exr" >/dev/null
  base=""
  for est in spectral hero per-channel; do
    secs=$(render "$mode" "$est" "$spp" 1 "$dir/${mode}_$est.exr")
    err=$(relmse "$dir/${mode}_$est.exr" "$dir/${mode}_reference.exr")
    eff=$(awk -v s="$secs" -v e="$err" 'BEGIN { printf "%.6g", 1.0 / (s * e) }')
    [ -n "$base" ] || base="$eff"
    printf '%-12s %-12s %9.2f %12.5f %12.2f\n' "$mode" "$est" "$secs" "$err" \
      "$(awk -v a="$eff" -v b="$base" 'BEGIN { print a / b }')"
  done
done
echo "(relMSE against a ${ref}-spp spectral reference, seed 99; crop $crop; $threads threads)"
