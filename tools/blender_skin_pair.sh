#!/usr/bin/env bash
# The bundled head in skinvdb and in Blender Cycles, side by side (README: Blender).
#   tools/blender_skin_pair.sh [--res 256] [--spp 64] [--cycles-spp 64] [--out out/blender_pair]
#
# skinvdb: scenes/head_voxel.json (voxel mode, the studio map) without its normal map, which
# the Cycles side lacks. Cycles: tools/blender_import_vdb.py --skin on the same grids' sidecar —
# the mesh, colour = `lut forward` of the coefficient texture, radius = the dermis mean
# free path — with the scene's camera and map. Both PNGs are sRGB of the linear render
# (skinvdb's preview at exposure 0, Cycles' Standard view). Writes OUT/skinvdb.png,
# OUT/cycles.png and OUT/pair.png (skinvdb left, Cycles right, labelled in DejaVu Sans). Makes
# out/skin.lut, out/head_coef.exr and out/head.vdb first when missing (as tools/demo.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${SKIN_BIN:-build/skinvdb}"
res=256
spp=64
cycles_spp=64
out=out/blender_pair
while [ $# -gt 0 ]; do
  case "$1" in
    --res) res="$2"; shift 2 ;;
    --spp) spp="$2"; shift 2 ;;
    --cycles-spp) cycles_spp="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h | --help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "blender_skin_pair.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -x "$BIN" ] || bash tools/build.sh release
command -v blender >/dev/null || { echo "blender_skin_pair.sh: blender not found (tools/setup.sh installs it)" >&2; exit 2; }
mkdir -p "$out"
. tools/head_grids.sh
head_grids

# The scene with its paths made relative to $out, the normal map dropped, res x res; and
# the camera and map in the script's terms.
read -r camera env < <(python3 - "$out/head.json" "$res" <<'PY'
import json, os, sys
dst, res = sys.argv[1], int(sys.argv[2])
scene = json.load(open("scenes/head_voxel.json"))
here = os.path.dirname(os.path.abspath(dst))
def rel(p):
    return os.path.relpath(os.path.abspath(os.path.join("scenes", p)), here)
scene["camera"]["resolution"] = [res, res]
env = None
for light in scene["lights"]:
    if light.get("type") == "environment":
        env = os.path.join("scenes", light["file"])
        light["file"] = rel(light["file"])
for obj in scene["objects"]:
    obj.pop("normal_map", None)
    for key in ("mesh", "volume", "coefficients"):
        if key in obj:
            obj[key] = rel(obj[key])
json.dump(scene, open(dst, "w"), indent=1)
cam = scene["camera"]
print("%s:%s:%s" % (",".join(map(str, cam["from"])), ",".join(map(str, cam["to"])), cam["fov"]), env)
PY
)

echo "== skinvdb: voxel mode, $res², $spp spp"
"$BIN" render "$out/head.json" -o "$out/skinvdb.exr" --png "$out/skinvdb.png" --spp "$spp" --seed 1 >/dev/null
echo "== Cycles: blender_import_vdb.py --skin, $res², $cycles_spp spp"
blender -b --factory-startup --python-exit-code 1 --python tools/blender_import_vdb.py -- out/head.vdb \
  --skin --lut out/skin.lut --skinvdb "$BIN" --camera "$camera" --env "$env" --show-background \
  --render "$out/cycles.png" --res "$res" --spp "$cycles_spp" --threads "$(nproc)" | grep '^blender_import_vdb'
oiiotool "$out/skinvdb.png" --ch R,G,B --text:x=8:y=22:size=16:color=1,1,1:font=DejaVuSans "skinvdb (voxel, $spp spp)" \
  "$out/cycles.png" --ch R,G,B --text:x=8:y=22:size=16:color=1,1,1:font=DejaVuSans "Cycles random walk ($cycles_spp spp)" \
  --mosaic 2x1 -o "$out/pair.png"
echo "wrote $out/pair.png (skinvdb left, Cycles right)"
