#!/usr/bin/env bash
# bench_invert.sh — albedo inversion: joint (the default) vs fast vs nearest vs mlp on a 2048² albedo
# (issues 7, 14).
# Usage: tools/bench_invert.sh [BUILD_DIR] [LUT]   (defaults: build, out/bench/skin.lut, built if absent)
# Prints time per method on the bundled head albedo upscaled to 2048² (oiiotool), PSNR vs truth on a
# synthetic coefficient map decoded with `lut forward`, and the paper's figures beside them.
# `nearest` is exhaustive: it runs on a 256² crop and its time is extrapolated (×64), said so below.
# (tools/bench_lut.sh runs it after building the table.)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
bin="$build/skinvdb"
out="$root/out/bench"
mkdir -p "$out"
lut="${2:-$out/skin.lut}"
[ -f "$lut" ] || "$bin" lut build -o "$lut" >/dev/null
[ -f "$out/head2048.png" ] || oiiotool "$root/scenes/head/albedo.jpg" --resize 2048x2048 -o "$out/head2048.png"
[ -f "$out/head256.png" ] || oiiotool "$out/head2048.png" --cut 256x256+896+896 -o "$out/head256.png"
mlp="$out/skin_mlp.bin"
[ -f "$mlp" ] || "$bin" lut train-mlp --lut "$lut" -o "$mlp" --seed 1 >/dev/null
field() { python3 -c "import json,sys; print(json.load(sys.stdin)['$1'])"; }

# synthetic truth: smooth gradients (a bilinear ramp over Cm, βm, Ch), decoded with the table, then inverted back
oiiotool --pattern fill:topleft=0.02,0.3,0.02:topright=0.14,0.3,0.02:bottomleft=0.02,0.7,0.17:bottomright=0.14,0.7,0.17 512x512 3 \
  --chnames melanin,blend,hemoglobin -d float -o "$out/truth.exr"
"$bin" lut forward --lut "$lut" "$out/truth.exr" -o "$out/truth_albedo.exr" >/dev/null

printf '%-8s %12s %12s %10s %10s %10s\n' method "2048² (s)" "colours" "PSNR Cm" "PSNR βm" "PSNR Ch"
for m in joint fast nearest mlp; do
  if [ "$m" = nearest ]; then
    s=$("$bin" lut invert --lut "$lut" "$out/head256.png" -o "$out/c_$m.exr" --method $m --json | field seconds)
    t=$(python3 -c "print(f'{$s*64:.1f}*')")
  else
    mlp_opt=(); [ "$m" = mlp ] && mlp_opt=(--mlp "$mlp")
    t=$("$bin" lut invert --lut "$lut" "$out/head2048.png" -o "$out/c_$m.exr" --method $m "${mlp_opt[@]}" --json |
      field seconds)
    t=$(printf '%.2f' "$t")
  fi
  # the truth was decoded by this table: no exposure fit (--albedo-scale 1); mlp: the net trained above
  extra=(--albedo-scale 1); [ "$m" = mlp ] && extra+=(--mlp "$mlp")
  cols=$("$bin" lut invert --lut "$lut" "$out/truth_albedo.exr" -o "$out/t_$m.exr" --method $m "${extra[@]}" --json |
    field colours)
  p=()
  for c in melanin blend hemoglobin; do
    p+=("$("$bin" compare "$out/t_$m.exr" "$out/truth.exr" --channels $c --json | field psnr)")
  done
  printf '%-8s %12s %12s %10.1f %10.1f %10.1f\n' $m "$t" "$cols" "${p[0]}" "${p[1]}" "${p[2]}"
done
echo "* nearest: measured on a 256² crop, time ×64 for 2048² (exhaustive, linear in texels)."
echo "paper: LUT lookup ~10 min for a 2K texture on a 4-core i7-7700; PNNet 3.5 s on a V100."
