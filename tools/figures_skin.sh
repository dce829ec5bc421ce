#!/usr/bin/env bash
# The paper's acquisition and editing figures on the bundled head (Figs. 8, 9, 10).
#   tools/figures_skin.sh --lut skin.lut [--albedo A] [--out DIR] [--size PX] [--spp N]
#                         [--bin SKINVDB] [--no-renders]
#
#   fig8.png   the biophysical maps recovered from the albedo (`lut invert`): melanin Cm,
#              blend βm and hemoglobin Ch in false colour (viridis), each with a scale bar
#              from 0 to the map's maximum (paper Fig. 8)
#   fig9.png   the albedo, the albedo decoded back from those maps (`lut forward`, the
#              paper's decoder) and their CIEDE2000 difference per texel (inferno, 0..5),
#              with the mean ΔE00 in the caption (paper Fig. 9)
#   fig10.png  the head rendered in voxel mode with each biological edit (`skinvdb edit`):
#              as acquired, tanned (melanin × 2), vitiligo on the forehead, freckles,
#              flushed cheeks (hemoglobin × 2.5), a thicker epidermis (0.25 mm), and a
#              tattoo (paper Fig. 10); each edit goes edit → voxelize → render
# Outputs under DIR (default out/figures): the figures, fig*.txt captions, and skin/ with
# the coefficient texture, residual, decoded albedo, masks, edited textures, grids, renders.
# Text is drawn by oiiotool with DejaVu Sans (Debian fonts-dejavu-core).
set -euo pipefail
cd "$(dirname "$0")/.."

lut=""
albedo=scenes/head/albedo.jpg
out=out/figures
size=192
spp=16
bin="${SKINVDB:-build/skinvdb}"
renders=1
while [ $# -gt 0 ]; do
  case "$1" in
    --lut) lut="$2"; shift 2 ;;
    --albedo) albedo="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --spp) spp="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --no-renders) renders=0; shift ;;
    -h | --help) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "figures_skin: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -n "$lut" ] || { echo "figures_skin: --lut is required" >&2; exit 2; }
work="$out/skin"
mkdir -p "$work"
font=DejaVuSans
panel=512

# scale_of IMAGE CHANNEL: the top of the channel's colour scale: mean + 4 standard deviations
# (out-of-gamut texels pinned at an axis end would otherwise set it), at most the maximum,
# rounded up to two significant digits.
scale_of() {
  oiiotool "$1" --ch "$2" --printstats 2>/dev/null | python3 -c '
import math, re, sys
text = sys.stdin.read()
get = lambda key: float(re.search(key + r": *([-0-9.eE+]+)", text).group(1))
v = min(get("Max"), get("Avg") + 4.0 * get("StdDev"))
if v <= 0:
    print(1)
else:
    e = math.floor(math.log10(v)) - 1
    print(f"{math.ceil(v / 10**e) * 10**e:.3g}")'
}

# false_colour_panel IMAGE CHANNEL MAX MAP TITLE OUT: a panel×panel map, a scale bar 0..MAX, labels.
false_colour_panel() {
  local img="$1" ch="$2" max="$3" map="$4" title="$5" dst="$6"
  local text=":color=0,0,0:font=$font"
  oiiotool --pattern fill:left=0:right=1 "${panel}x24" 1 --colormap "$map" -o "$work/.bar.png"
  oiiotool "$img" --ch "$ch" --mulc "$(python3 -c "print(1 / $max)")" --clamp:min=0:max=1 --colormap "$map" \
    --resize "${panel}x${panel}" -o "$work/.map.png"
  oiiotool --create "${panel}x$((panel + 90))" 3 --fill:color=1,1,1 "${panel}x$((panel + 90))" \
    --text:x=4:y=$((panel + 52)):size=18$text "0" \
    --text:x=$((panel - 4)):y=$((panel + 52)):size=18$text:xalign=right "$max" \
    --text:x=$((panel / 2)):y=$((panel + 80)):size=22$text:xalign=center "$title" \
    "$work/.map.png" --swap --paste +0+0 "$work/.bar.png" --swap --paste +0+$((panel + 8)) -o "$dst"
  rm -f "$work/.bar.png" "$work/.map.png"
}

# image_panel IMAGE TITLE OUT: an sRGB image resized to the panel with a title below.
image_panel() {
  local text=":color=0,0,0:font=$font"
  oiiotool "$1" --ch R,G,B --resize "${panel}x${panel}" -o "$work/.img.png"
  oiiotool --create "${panel}x$((panel + 90))" 3 --fill:color=1,1,1 "${panel}x$((panel + 90))" \
    --text:x=$((panel / 2)):y=$((panel + 80)):size=22$text:xalign=center "$2" \
    "$work/.img.png" --swap --paste +0+0 -o "$3"
  rm -f "$work/.img.png"
}

echo "== figures_skin: invert $albedo through $lut"
"$bin" lut invert --lut "$lut" "$albedo" -o "$work/coef.exr" --residual "$work/residual.exr" \
  --gamut-mask "$work/gamut.exr" --uncertainty "$work/uncertainty.exr" --json >"$work/invert.json"
"$bin" lut forward --lut "$lut" "$work/coef.exr" -o "$work/decoded.png"

# ------------------------------------------------------------ Fig. 8: the maps
m_max=$(scale_of "$work/coef.exr" melanin)
b_max=1
h_max=$(scale_of "$work/coef.exr" hemoglobin)
false_colour_panel "$work/coef.exr" melanin "$m_max" viridis "melanin Cm" "$work/fig8_melanin.png"
false_colour_panel "$work/coef.exr" blend "$b_max" viridis "blend (eumelanin share)" "$work/fig8_blend.png"
false_colour_panel "$work/coef.exr" hemoglobin "$h_max" viridis "hemoglobin Ch" "$work/fig8_hemoglobin.png"
oiiotool "$work/fig8_melanin.png" "$work/fig8_blend.png" "$work/fig8_hemoglobin.png" --mosaic:pad=8 3x1 -o "$out/fig8.png"
# tv IMAGE CHANNELS: total variation per texel, mean |dI/dx| + |dI/dy| averaged over the channels.
tv() {
  local img="$1" chs="$2" w h
  read -r w h < <(oiiotool --info "$img" | sed -n 's/.*: *\([0-9]*\) x *\([0-9]*\),.*/\1 \2/p')
  local n; n=$(echo "$chs" | tr ',' ' ' | wc -w)
  local dx dy
  dx=$(oiiotool "$img" --ch "$chs" --cut "$((w - 1))x${h}+1+0" --origin +0+0 "$img" --ch "$chs" --cut "$((w - 1))x${h}+0+0" \
    --sub --abs --printstats 2>/dev/null | sed -n 's/.*Stats Avg: *\([^(]*\).*/\1/p')
  dy=$(oiiotool "$img" --ch "$chs" --cut "${w}x$((h - 1))+0+1" --origin +0+0 "$img" --ch "$chs" --cut "${w}x$((h - 1))+0+0" \
    --sub --abs --printstats 2>/dev/null | sed -n 's/.*Stats Avg: *\([^(]*\).*/\1/p')
  python3 -c "import sys; a = [float(v) for v in '$dx'.split()]; b = [float(v) for v in '$dy'.split()]; print(f'{(sum(a) + sum(b)) / $n:.5f}')"
}
oiiotool "$albedo" --ch R,G,B --colorconvert sRGB linear -d float -o "$work/albedo_linear.exr"
tv_blend=$(tv "$work/coef.exr" blend)
tv_albedo=$(tv "$work/albedo_linear.exr" R,G,B)
tv_ok=$(python3 -c "print('within' if $tv_blend <= 2 * $tv_albedo else 'NOT within')")
cat >"$out/fig8.txt" <<EOF
Fig. 8 — biophysical maps of the bundled head recovered from its albedo by \`skinvdb lut invert\`
(method and timing in skin/invert.json), false colour, scale 0..max: Cm 0..$m_max, blend 0..$b_max, Ch 0..$h_max
(scales: mean + 4 standard deviations; out-of-gamut texels at an axis' upper end are filled from
neighbouring skin, see skin/gamut.exr). Total variation per texel: blend $tv_blend, the linear albedo
$tv_albedo (mean over R, G, B): the blend map's is $tv_ok twice the albedo's.
Table: $lut.
EOF

# ------------------------------------------------------------ Fig. 9: albedo vs decoded, ΔE00
mean_de=$(python3 -c "import json; d = json.load(open('$work/invert.json')); print(f\"{d['mean_residual_de00']:.3f}\")")
image_panel "$albedo" "albedo" "$work/fig9_albedo.png"
image_panel "$work/decoded.png" "decoded (lut forward)" "$work/fig9_decoded.png"
false_colour_panel "$work/residual.exr" dE00 5 inferno "CIEDE2000 (mean $mean_de)" "$work/fig9_de.png"
oiiotool "$work/fig9_albedo.png" "$work/fig9_decoded.png" "$work/fig9_de.png" --mosaic:pad=8 3x1 -o "$out/fig9.png"
python3 - "$work/invert.json" >"$out/fig9.txt" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
print("Fig. 9 — the albedo, the albedo decoded from the recovered maps (lut forward), and their CIEDE2000 per texel.")
print(f"method {d['method']}: {d['texels']} texels, {d['out_of_gamut']} out of gamut (dE00 > 1), "
      f"{d['filled']} of them filled from neighbouring skin; "
      f"mean dE00 {d['mean_residual_de00']:.3f}, over in-gamut texels {d['mean_residual_in_gamut_de00']:.3f}, "
      f"max {d['max_residual_de00']:.2f}; {d['seconds']:.2f} s")
PY

[ "$renders" -eq 1 ] || { echo "== figures_skin: fig8.png, fig9.png in $out (renders skipped)"; exit 0; }

# ------------------------------------------------------------ Fig. 10: edits, rendered
# Masks and the tattoo in the head's UV layout (the face fills the middle of the texture).
read -r tw th < <(oiiotool --info "$work/coef.exr" | sed -n 's/.*: *\([0-9]*\) x *\([0-9]*\),.*/\1 \2/p')
sx() { echo $(( $1 * tw / 1024 )); }
sy() { echo $(( $1 * th / 1024 )); }
oiiotool --create "${tw}x${th}" 1 --box:color=1:fill=1 "$(sx 400),$(sy 70),$(sx 560),$(sy 200)" \
  --box:color=1:fill=1 "$(sx 520),$(sy 110),$(sx 640),$(sy 240)" -d uint8 -o "$work/vitiligo_mask.png"
oiiotool --create "${tw}x${th}" 1 --box:color=1:fill=1 "$(sx 300),$(sy 420),$(sx 420),$(sy 580)" \
  --box:color=1:fill=1 "$(sx 600),$(sy 420),$(sx 720),$(sy 580)" --blur 61x61 -d uint8 -o "$work/flush_mask.png"
oiiotool --create "${tw}x${th}" 4 \
  --text:x="$(sx 512)":y="$(sy 175)":size="$(sy 70)":color=0.04,0.07,0.25,1:font=$font:xalign=center "skin" \
  -d uint8 -o "$work/tattoo_ink.png"
declare -a names=(acquired tanned vitiligo freckles flushed thicker tattoo)
declare -a titles=("as acquired" "tanned: melanin x 2" "vitiligo" "freckles" "flushed: Ch x 2.5" "epidermis 0.25 mm" "tattoo")
declare -a edits=(
  ""
  "--tan 2"
  "--vitiligo $work/vitiligo_mask.png --feather 6"
  "--freckles 600 --seed 3"
  "--flush 2.5 --flush-mask $work/flush_mask.png"
  "--thickness-mm 0.25"
  "--tattoo $work/tattoo_ink.png"
)
captions=()
for i in "${!names[@]}"; do
  n="${names[$i]}"
  coef="$work/coef.exr"
  if [ -n "${edits[$i]}" ]; then
    # shellcheck disable=SC2086
    "$bin" edit "$work/coef.exr" ${edits[$i]} -o "$work/coef_$n.exr"
    coef="$work/coef_$n.exr"
  fi
  echo "== figures_skin: $n: voxelize + render"
  "$bin" voxelize --mesh scenes/head/head.obj --coefficients "$coef" --unit-mm 48 -o "$work/head_$n.vdb" >/dev/null
  python3 - "$work/head_$n.nvdb" "$size" "$spp" "$coef" >"$work/scene_$n.json" <<'PY'
import json, os, sys
scene = json.load(open("scenes/head_voxel.json"))
scene["camera"]["resolution"] = [int(sys.argv[2]), int(sys.argv[2])]
scene["integrator"]["spp"] = int(sys.argv[3])
for light in scene["lights"]:
    if "file" in light:
        light["file"] = os.path.abspath(os.path.join("scenes", light["file"]))
for o in scene["objects"]:
    for key in ("mesh", "normal_map"):
        if key in o:
            o[key] = os.path.abspath(os.path.join("scenes", o[key]))
    o["volume"] = os.path.abspath(sys.argv[1])
    o["coefficients"] = os.path.abspath(sys.argv[4])
print(json.dumps(scene, indent=1))
PY
  "$bin" render "$work/scene_$n.json" -o "$work/render_$n.exr" --png "$work/render_$n.png" 2>"$work/render_$n.log"
  image_panel "$work/render_$n.png" "${titles[$i]}" "$work/fig10_$n.png"
  captions+=("${titles[$i]}: skinvdb edit ${edits[$i]:-(none)}")
done
oiiotool "$work"/fig10_{acquired,tanned,vitiligo,freckles}.png "$work"/fig10_{flushed,thicker,tattoo,acquired}.png \
  --mosaic:pad=8 4x2 -o "$out/fig10.png"
{
  echo "Fig. 10 — the head in voxel mode ($size px, $spp spp, studio light) with each biological edit applied to the"
  echo "recovered coefficient texture, then voxelized and rendered (the last panel repeats the unedited head):"
  printf '  %s\n' "${captions[@]}"
} >"$out/fig10.txt"
echo "== figures_skin: fig8.png, fig9.png, fig10.png in $out"
