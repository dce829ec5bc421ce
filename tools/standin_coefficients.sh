#!/usr/bin/env bash
# A stand-in coefficient texture for the bundled head until the LUT inversion lands:
# melanin from the albedo's darkness, hemoglobin from its redness, blend 0.5 (oiiotool).
#   tools/standin_coefficients.sh ALBEDO OUT.exr
set -euo pipefail
albedo="$1"
out="$2"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
oiiotool "$albedo" --colorconvert sRGB linear -d float --chsum:weight=0.2126,0.7152,0.0722 \
  --mulc -0.25 --addc 0.12 --clamp:min=0.005:max=0.35 -o "$tmp/melanin.exr"
oiiotool "$albedo" --colorconvert sRGB linear -d float --chsum:weight=1,-1,0 \
  --mulc 0.12 --addc 0.005 --clamp:min=0.001:max=0.1 -o "$tmp/hemoglobin.exr"
size="$(oiiotool --info "$albedo" | sed -n 's/.*: *\([0-9]*\) x *\([0-9]*\),.*/\1x\2/p')"
oiiotool "$tmp/melanin.exr" --pattern constant:color=0.5 "$size" 1 "$tmp/hemoglobin.exr" \
  --chappend --chappend --chnames melanin,blend,hemoglobin -d float -o "$out"
