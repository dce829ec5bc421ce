#!/usr/bin/env bash
# The paper's swatch figures of homogeneous skin (Figs. 5, 6, 7) as labelled contact sheets.
#   tools/figures.sh [--spp N] [--size PX] [--out DIR] [--jobs N] [--bin SKINVDB]
#
# Each swatch is a skin sphere of radius 4 mm (one scene unit, unit_mm 4) seen from the
# front under an overcast sky: an environment map made here (DIR/sky.exr) whose radiance
# falls linearly in latitude from 3 at the zenith to 0.25 at the horizon and on to 0.01
# at the nadir. It is grey, so the skin's hue is not mixed with an environment's colours,
# it lights the sphere from above, which shows its shape, and, being smooth, it keeps the
# spheres far less noisy than a directional key light does (per-pixel relative standard
# deviation about 0.4 at 32 spp against about 1.5 with scenes/sphere.json's sky + sun, or
# 0.7 under scenes/studio.exr). The background reads as mid grey. Under each sphere a
# colour chip shows the skin's own reflectance: an 8 x 8 px orthographic view of the top
# of a 60 mm skin box under a uniform white sky, averaged (white = reflectance 1; at 8 x
# spp it is far less noisy than the sphere). Under the chip, the parameter values.
#   Fig. 5: blend (eumelanin share) 0.1 -> 1.0 at Cm 0.02, Ch 0.025, t 0.2 mm
#   Fig. 6: epidermis thickness 0.1 -> 0.5 mm at Cm 0.025, Ch 0.02, blend 0.5
#   Fig. 7: Cm 0.005 -> 0.4 across x Ch 0.001 -> 0.1 down, at blend 0.5, t 0.1 mm
# Every swatch: ior 1.4, roughness 0.35 (Beckmann), oxygenation 0.75, fixed seeds.
# Outputs under DIR (default out/figures): fig5.png, fig6.png, fig7.png (sRGB sheets),
# fig5.txt ... (captions: settings, per-swatch values, timing), swatches.csv (the chips'
# linear RGB with standard errors, luminance and R/G), the generated scenes/ and the
# renders/ (EXR). Renders run --jobs at a time (default: one per core), one thread each,
# so that process start-up overlaps rendering; images do not depend on it. Text is drawn
# by oiiotool with the DejaVu Sans font (Debian fonts-dejavu-core).
set -euo pipefail
caller="$PWD"
cd "$(dirname "$0")/.."

spp=32
size=96
out=out/figures
jobs="$(nproc 2>/dev/null || echo 2)"
bin="${SKINVDB:-build/skinvdb}"

usage() {
  sed -n '2,3p' "$0" | sed 's/^# *//'
  echo "  --spp N      samples per pixel of the spheres (default 32; the chips take 8 x N)"
  echo "  --size PX    swatch size in pixels, 48..1024 (default 96)"
  echo "  --out DIR    output directory (default out/figures)"
  echo "  --jobs N     renders at a time (default: the number of cores)"
  echo "  --bin PATH   the skinvdb binary (default \$SKINVDB or build/skinvdb)"
}

die() { echo "figures: $*" >&2; exit 2; }
is_int() { [[ "$1" =~ ^[0-9]+$ ]]; }

while [ $# -gt 0 ]; do
  case "$1" in
    --spp|--size|--out|--jobs|--bin)
      [ $# -ge 2 ] || die "$1: missing value"
      case "$1" in
        --spp) spp="$2" ;; --size) size="$2" ;; --jobs) jobs="$2" ;;
        --out) out="$2"; [[ "$out" = /* ]] || out="$caller/$out" ;;   # relative to the caller
        --bin) bin="$2"; [[ "$bin" = /* ]] || bin="$caller/$bin" ;;
      esac
      shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "$1: unknown option (see --help)" ;;
  esac
done
{ is_int "$spp" && [ "$spp" -ge 1 ] && [ "$spp" -le 100000 ]; } || die "--spp: expected an integer in 1..100000, got '$spp'"
{ is_int "$size" && [ "$size" -ge 48 ] && [ "$size" -le 1024 ]; } || die "--size: expected an integer in 48..1024, got '$size'"
{ is_int "$jobs" && [ "$jobs" -ge 1 ]; } || die "--jobs: expected a positive integer, got '$jobs'"
[ -x "$bin" ] || die "$bin: no skinvdb binary (build with tools/build.sh, or pass --bin)"
command -v oiiotool >/dev/null || die "oiiotool: not found (Debian openimageio-tools; run tools/setup.sh)"

mkdir -p "$out/scenes" "$out/renders"
# The overcast sky: 512 x 256 equirectangular, zenith row first (oiiotool's --paste puts the
# image under the top of the stack into the top one).
oiiotool --pattern fill:top=0.25,0.25,0.25:bottom=0.01,0.01,0.01 512x128 3 \
  --pattern fill:top=3,3,3:bottom=0.25,0.25,0.25 512x128 3 \
  --pattern constant:color=0,0,0 512x256 3 --paste +0+0 --paste +0+128 -d float -o "$out/sky.exr"
csv="$out/swatches.csv"
echo "figure,name,melanin,blend,hemoglobin,thickness_mm,R,G,B,R_err,G_err,B_err,luminance,R_over_G" > "$csv"
threads=0                          # 0: all cores (one job at a time)
if [ "$jobs" -gt 1 ]; then threads=1; fi

font=DejaVuSans                    # oiiotool's default face is missing on Debian; name one
font_px=$(( size / 8 > 10 ? size / 8 : 10 ))
line_px=$(( font_px + 4 ))
chip_px=$(( size / 6 ))
pad=4
bg=0.012,0.012,0.012               # linear grey behind the tiles
chip_spp=$(( spp * 8 ))

# ------------------------------------------------------------------------ scenes

# write_scenes NAME CM BLEND CH T: the sphere scene and the chip scene of one swatch.
write_scenes() {
  local name="$1" cm="$2" blend="$3" ch="$4" t="$5"
  local skin="\"mode\": \"homogeneous\", \"melanin\": $cm, \"blend\": $blend, \"hemoglobin\": $ch,
     \"oxygenation\": 0.75, \"thickness_mm\": $t, \"ior\": 1.4, \"roughness\": 0.35"
  cat > "$out/scenes/$name.json" <<EOF
{
  "unit_mm": 4,
  "camera": {"from": [0, 0, 4.4], "to": [0, 0, 0], "fov": 30, "resolution": [$size, $size]},
  "lights": [{"type": "environment", "file": "../sky.exr"}],
  "objects": [
    {"type": "skin", "sphere": {"center": [0, 0, 0], "radius": 1, "subdivisions": 64},
     $skin}
  ],
  "integrator": {"spp": $spp, "seed": 1}
}
EOF
  cat > "$out/scenes/${name}_chip.json" <<EOF
{
  "unit_mm": 1,
  "camera": {"type": "orthographic", "from": [0, 10, 0], "to": [0, 0, 0], "up": [0, 0, -1], "width": 2,
             "resolution": [8, 8]},
  "lights": [{"type": "background", "radiance": [1, 1, 1]}],
  "objects": [
    {"type": "skin", "box": {"min": [-30, -60, -30], "max": [30, 0, 30]},
     $skin}
  ],
  "integrator": {"spp": $chip_spp, "seed": 2}
}
EOF
}

# The swatches of the figure being built (reset by sheet).
names=() params=() labels=() labels2=()

# swatch NAME CM BLEND CH T LABEL [LABEL2]: add a swatch to the current figure.
swatch() {
  write_scenes "$1" "$2" "$3" "$4" "$5"
  names+=("$1"); params+=("$2,$3,$4,$5"); labels+=("$6"); labels2+=("${7:-}")
}

# ------------------------------------------------------------------------ rendering

# render_all: render every sphere and chip of the current figure, $jobs at a time.
render_all() {
  local n
  for n in "${names[@]}"; do
    printf '%s\0%s\0' "$out/scenes/$n.json" "$out/renders/$n.exr"
    printf '%s\0%s\0' "$out/scenes/${n}_chip.json" "$out/renders/${n}_chip.exr"
  done | xargs -0 -n 2 -P "$jobs" sh -c '
      if "$0" render "$2" -o "$3" --no-png --threads "$1" > "$3.log" 2>&1; then rm -f "$3.log"
      else echo "figures: $2: render failed:" >&2; cat "$3.log" >&2; exit 1; fi' "$bin" "$threads" \
    || die "rendering failed (see above)"
}

# read_chips: chips[i] = "R,G,B" (linear mean) and errs[i] = "eR,eG,eB" (standard error of
# that mean, from the variance AOV: sqrt(mean variance / 64)) for every swatch.
read_chips() {
  local files=() n
  for n in "${names[@]}"; do files+=("$out/renders/${n}_chip.exr"); done
  mapfile -t chips < <(oiiotool --stats "${files[@]}" | awk '/Stats Avg:/ {printf "%.6f,%.6f,%.6f\n", $3, $4, $5}')
  mapfile -t errs < <(oiiotool --stats "${files[@]}" |
                      awk '/Stats Avg:/ {printf "%.6f,%.6f,%.6f\n", sqrt($16 / 64), sqrt($17 / 64), sqrt($18 / 64)}')
  [ "${#chips[@]}" -eq "${#names[@]}" ] || die "$out/renders: could not read the chips' means"
}

# ------------------------------------------------------------------------ sheets

# sheet FIG COLS ROWS TITLE SUBTITLE: render the current figure's swatches, assemble them
# into FIG.png (tiles: sphere, chip, labels; a title above), write FIG.txt and CSV rows.
sheet() {
  local fig="$1" cols="$2" rows="$3" title="$4" subtitle="$5"
  local start; start=$(date +%s.%N)
  render_all
  read_chips
  local lines=1 i
  for i in "${!names[@]}"; do if [ -n "${labels2[$i]}" ]; then lines=2; fi; done
  local tile_h=$(( size + chip_px + lines * line_px + 4 ))
  local width=$(( cols * size + (cols + 1) * pad ))
  local title_h=$(( 3 * line_px + 6 ))
  local height=$(( title_h + rows * tile_h + rows * pad ))
  local text=":size=$font_px:color=1,1,1:font=$font"
  # Each picture is pushed before the background it is pasted into. Text is drawn on generated images only
  # (oiiotool 2.4 aborts drawing on an image read from a file).
  local cmd=()
  for i in "${!names[@]}"; do
    cmd+=("$out/renders/${names[$i]}.exr" --ch R,G,B
      --pattern constant:color=$bg "${size}x${tile_h}" 3
      --text:x=$(( size / 2 )):y=$(( size + chip_px + line_px ))$text:xalign=center "${labels[$i]}")
    if [ -n "${labels2[$i]}" ]; then
      cmd+=(--text:x=$(( size / 2 )):y=$(( size + chip_px + 2 * line_px ))$text:xalign=center "${labels2[$i]}")
    fi
    cmd+=(--paste +0+0 --pattern constant:color="${chips[$i]}" "${size}x${chip_px}" 3 --swap --paste +0+$size)
  done
  cmd+=(--mosaic:pad=$pad "${cols}x${rows}"
    --pattern constant:color=$bg "${width}x${height}" 3
    --text:x=$pad:y=$(( line_px + 2 ))$text "$title"
    --text:x=$pad:y=$(( 2 * line_px + 2 ))$text "$subtitle"
    --text:x=$pad:y=$(( 3 * line_px + 2 )):size=$font_px:color=0.3,0.3,0.3:font=$font
      "$spp spp; chips: flat-patch reflectance"
    --paste +$pad+$title_h --colorconvert linear sRGB -d uint8 -o "$out/$fig.png")
  oiiotool "${cmd[@]}"
  local seconds; seconds=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
  for i in "${!names[@]}"; do
    awk -F, -v f="$fig" -v n="${names[$i]}" -v p="${params[$i]}" -v e="${errs[$i]}" '{
          printf "%s,%s,%s,%s,%s,%.6f,%.4f\n", f, n, p, $0, e, 0.2126 * $1 + 0.7152 * $2 + 0.0722 * $3, $1 / $2
        }' <<< "${chips[$i]}" >> "$csv"
  done
  {
    echo "$title $subtitle"
    echo "Spheres: radius 4 mm, $size px, $spp spp, seed 1, under sky.exr: an overcast grey sky whose radiance"
    echo "  falls linearly in latitude from 3 (zenith) to 0.25 (horizon) to 0.01 (nadir)."
    echo "Chips: 8 x 8 px orthographic view of the top of a 60 mm skin box under a uniform white sky,"
    echo "  $chip_spp spp, seed 2, averaged; shown as sRGB with white = reflectance 1."
    echo "All swatches: homogeneous mode, ior 1.4, roughness 0.35 (Beckmann), oxygenation 0.75."
    echo "Swatches left to right, top to bottom (chip linear RGB):"
    for i in "${!names[@]}"; do
      IFS=, read -r cm blend ch t <<< "${params[$i]}"
      printf '  %-22s Cm %-6s blend %-4s Ch %-6s t %-4s mm   RGB %s\n' "${names[$i]}" "$cm" "$blend" "$ch" "$t" \
        "${chips[$i]}"
    done
    echo "Rendered and assembled in $seconds s (${#names[@]} swatches, $jobs jobs)."
  } > "$out/$fig.txt"
  echo "figures: $out/$fig.png: ${#names[@]} swatches in $seconds s"
  names=() params=() labels=() labels2=()
}

# ------------------------------------------------------------------------ the figures

for blend in 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9 1.0; do
  swatch "fig5_blend_$blend" 0.02 "$blend" 0.025 0.2 "blend $blend"
done
sheet fig5 10 1 "Fig. 5: blend (eumelanin share) 0.1 -> 1.0," "Cm 0.02, Ch 0.025, t 0.2 mm"

for t in 0.1 0.2 0.3 0.4 0.5; do
  swatch "fig6_t_$t" 0.025 0.5 0.02 "$t" "t $t mm"
done
sheet fig6 5 1 "Fig. 6: epidermis t 0.1 -> 0.5 mm," "Cm 0.025, Ch 0.02, blend 0.5"

for ch in 0.001 0.01 0.03 0.06 0.1; do
  for cm in 0.005 0.05 0.1 0.2 0.3 0.4; do
    swatch "fig7_cm_${cm}_ch_$ch" "$cm" 0.5 "$ch" 0.1 "Cm $cm" "Ch $ch"
  done
done
sheet fig7 6 5 "Fig. 7: melanin Cm 0.005 -> 0.4 across," "hemoglobin Ch 0.001 -> 0.1 down; blend 0.5, t 0.1 mm"

echo "figures: done: $out/fig5.png $out/fig6.png $out/fig7.png; captions $out/fig*.txt; chips $csv"
