#!/usr/bin/env bash
# Noise per CPU second — skinvdb's figure of merit (SPEC §6) — beside Blender Cycles'
# random walk on matched scenes.
#
#   tools/bench_noise.sh [--scenes sky,sun,head] [--spp 16,64] [--res 256] [--head-res 128]
#                        [--head-modes homogeneous,voxel,uv] [--no-cycles] [--no-old] [--out DIR]
#
# The metric: every render is made twice, with seeds 1 and 2 and everything else equal (a
# and b); `skinvdb compare a b --noise` averages (a - b)² / 2 / (((a + b) / 2)² + 1e-4) over
# the object's pixels (skinvdb's depth AOV, Cycles' alpha): relvar, one render's relative
# variance. Efficiency = 1 / (relvar × CPU seconds of one render): user + sys of the whole
# skinvdb process (start-up and scene build included), against the process CPU time of
# Cycles' render call (scene sync, BVH build and samples; tools/cycles/skin.py). The table
# gives it for skinvdb's default estimator ("new": chromatic flights + volume NEE), the
# previous default ("old": spectral tracking, NEE at surfaces only) and Cycles, with the
# ratio to Cycles; "64/16" is relvar at the largest spp over relvar at the smallest scaled
# by their spp ratio (a quarter for 16 and 64): 1 for finite variance, where relvar falls
# as 1/spp; "rays" is the share of samples perf puts in Embree (when perf can run).
#
# Scenes (skinvdb's JSON under the output folder, Cycles' from the same numbers):
#   sky   a skin sphere (radius 10 mm, seen from 50 mm, default skin) under a uniform sky
#   sun   the same under a sun of irradiance 3 plus a sky of 0.1
#   head  the bundled head under the studio environment (no normal map in either renderer),
#         in each of --head-modes; voxel and uv read out/head.nvdb and out/head_coef.exr
#         (tools/demo.sh makes them; this script makes them when they are missing).
# Cycles' material: subsurface colour = the slab Rd of the default skin, radius = the dermis
# mean free path, IOR 1.4, roughness 0.35 (tools/cycles/skin.py says what differs).
# Blender is installed here (Debian's package) when missing; CI never runs this script.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${SKIN_BIN:-build/skinvdb}"
scenes=sky,sun,head
spps=16,64
res=256
head_res=128
head_modes=homogeneous,voxel,uv
cycles=1
old=1
out=out/bench_noise
while [ $# -gt 0 ]; do
  case "$1" in
    --scenes) scenes="$2"; shift 2 ;;
    --spp) spps="$2"; shift 2 ;;
    --res) res="$2"; shift 2 ;;
    --head-res) head_res="$2"; shift 2 ;;
    --head-modes) head_modes="$2"; shift 2 ;;
    --no-cycles) cycles=0; shift ;;
    --no-old) old=0; shift ;;
    --out) out="$2"; shift 2 ;;
    *) echo "bench_noise.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -x "$BIN" ] || bash tools/build.sh release
if [ "$cycles" = 1 ] && ! command -v blender >/dev/null; then
  echo "== installing Debian's blender for the comparison (about 375 MB)"
  if [ "$(id -u)" = 0 ]; then apt-get install -y --no-install-recommends blender >/dev/null
  else sudo apt-get install -y --no-install-recommends blender >/dev/null; fi
fi
mkdir -p "$out"
threads=2
IFS=, read -r -a spp_list <<<"$spps"
IFS=, read -r -a scene_list <<<"$scenes"
IFS=, read -r -a mode_list <<<"$head_modes"
spp_lo="${spp_list[0]}"
spp_hi="${spp_list[${#spp_list[@]}-1]}"

# ---------------------------------------------------------------- scene files
write_sphere() { # name lights-json
  cat >"$out/$1.json" <<EOF
{"unit_mm": 10.0,
 "camera": {"type": "perspective", "from": [0, 0, 5], "to": [0, 0, 0], "up": [0, 1, 0], "fov": 30, "resolution": [$res, $res]},
 "lights": [$2],
 "objects": [{"type": "skin", "sphere": {"center": [0, 0, 0], "radius": 1, "subdivisions": 96}, "mode": "homogeneous",
              "thickness_mm": 0.1, "melanin": 0.02, "blend": 0.5, "hemoglobin": 0.025, "ior": 1.4, "roughness": 0.35}],
 "integrator": {"spp": 16, "seed": 1}}
EOF
}
write_sphere sky '{"type": "background", "radiance": [1, 1, 1]}'
write_sphere sun '{"type": "background", "radiance": [0.1, 0.1, 0.1]}, {"type": "directional", "direction": [-0.5, -0.5, -0.7], "irradiance": [3, 3, 3]}'

. tools/head_grids.sh
head_ready=0
prepare_head() {
  [ "$head_ready" = 1 ] && return
  head_grids
  python3 - "$out/head.json" "$head_res" <<'PY'
import json, os, sys
dst, res = sys.argv[1], int(sys.argv[2])
scene = json.load(open("scenes/head_uv.json"))
here = os.path.dirname(os.path.abspath(dst))
def rel(p):
    return os.path.relpath(os.path.abspath(os.path.join("scenes", p)), here)
scene["camera"]["resolution"] = [res, res]
for light in scene["lights"]:
    if "file" in light:
        light["file"] = rel(light["file"])
for obj in scene["objects"]:
    obj.pop("normal_map", None)
    for key in ("mesh", "volume", "coefficients"):
        if key in obj:
            obj[key] = rel(obj[key])
json.dump(scene, open(dst, "w"), indent=1)
PY
  head_ready=1
}

# ---------------------------------------------------------------- measuring
cpu_of() { awk '{printf "%.3f", $1 + $2}' "$1"; }

# skinvdb: label scene-json spp extra-args... -> "relvar cpu rays"
measure_skinvdb() {
  local label="$1" scene="$2" spp="$3"; shift 3
  local cpu=0
  for seed in 1 2; do
    /usr/bin/time -f "%U %S" -o "$out/$label.$seed.time" \
      "$BIN" render "$scene" -o "$out/$label.$seed.exr" --spp "$spp" --seed "$seed" --threads "$threads" --no-png "$@" \
      >/dev/null 2>"$out/$label.$seed.log"
    cpu=$(python3 -c "print($cpu + $(cpu_of "$out/$label.$seed.time") / 2)")
  done
  local relvar
  relvar=$("$BIN" compare "$out/$label.1.exr" "$out/$label.2.exr" --noise --json |
    python3 -c "import json, sys; print(json.load(sys.stdin)['relvar'])")
  local rays=-
  if command -v perf >/dev/null && perf record -q -o "$out/$label.perf" "$BIN" render "$scene" -o "$out/$label.p.exr" \
      --spp "$(( spp < 8 ? spp : 8 ))" --seed 3 --threads "$threads" --no-png "$@" >/dev/null 2>&1; then
    rays=$(perf report -q -i "$out/$label.perf" --sort dso --stdio 2>/dev/null |
      awk '/libembree/ {gsub("%", "", $1); s += $1} END {printf "%.0f%%", s}')
    rm -f "$out/$label.perf" "$out/$label.p.exr" "$out/$label.p.png"
  fi
  echo "$relvar $cpu $rays"
}

# Cycles: label light spp [skin.py args...] -> "relvar cpu -"
measure_cycles() {
  local label="$1" light="$2" spp="$3"; shift 3
  local cpu=0
  for seed in 1 2; do
    local c
    c=$(blender -b --factory-startup --python tools/cycles/skin.py -- --light "$light" --spp "$spp" --seed "$seed" \
      --threads "$threads" -o "$out/$label.$seed.exr" "$@" 2>&1 | awk '/^cycles_cpu_seconds/ {print $2}')
    [ -n "$c" ] || { echo "bench_noise.sh: Cycles failed (see blender's output)" >&2; exit 1; }
    cpu=$(python3 -c "print($cpu + $c / 2)")
  done
  local relvar
  relvar=$("$BIN" compare "$out/$label.1.exr" "$out/$label.2.exr" --noise --json |
    python3 -c "import json, sys; print(json.load(sys.stdin)['relvar'])")
  echo "$relvar $cpu -"
}

results="$out/results.txt"
: >"$results"
record() { # scene renderer spp "relvar cpu rays"
  echo "$1 $2 $3 $4" >>"$results"
  set -- $1 $2 $3 $4
  printf '  %-18s %-10s %5s spp  relvar %-10.5g cpu %7.2f s  efficiency %-8.4g rays %s\n' "$1" "$2" "$3" "$4" "$5" \
    "$(python3 -c "print(1 / ($4 * $5))")" "$6"
}

for scene in "${scene_list[@]}"; do
  case "$scene" in
    sky|sun)
      targets=("$scene")
      ;;
    head)
      prepare_head
      targets=()
      for m in "${mode_list[@]}"; do targets+=("head_$m"); done
      ;;
    *) echo "bench_noise.sh: unknown scene $scene" >&2; exit 2 ;;
  esac
  for target in "${targets[@]}"; do
    echo "== $target"
    json="$out/$scene.json"
    extra=()
    case "$target" in head_*) extra=(--mode "${target#head_}") ;; esac
    for spp in "${spp_list[@]}"; do
      record "$target" new "$spp" "$(measure_skinvdb "$target.new.$spp" "$json" "$spp" "${extra[@]}")"
    done
    if [ "$old" = 1 ]; then
      for spp in "${spp_list[@]}"; do
        record "$target" old "$spp" "$(measure_skinvdb "$target.old.$spp" "$json" "$spp" "${extra[@]}" \
          --estimator spectral --nee surface)"
      done
    fi
    if [ "$cycles" = 1 ] && [ "$target" = "$scene" -o "$target" = head_homogeneous ]; then
      if [ "$scene" = head ]; then
        cyc=(--mesh scenes/head/head.obj --camera "3.6,2.4,14.5:0,1.55,0.5:25" --radius-scale "$(python3 -c 'print(1/48)')"
             --env scenes/studio.exr --res "$head_res")
        light=env
      else
        cyc=(--res "$res"); light="$scene"
      fi
      for spp in "${spp_list[@]}"; do
        record "$scene" cycles "$spp" "$(measure_cycles "$scene.cycles.$spp" "$light" "$spp" "${cyc[@]}")"
      done
    fi
  done
done

echo
echo "== summary (efficiency = 1 / (relvar x CPU s); ratios measured in this run)"
python3 - "$results" "$spp_lo" "$spp_hi" <<'PY'
import sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
lo, hi = sys.argv[2], sys.argv[3]
eff = {(s, r, n): 1.0 / (float(v) * float(c)) for s, r, n, v, c, _ in rows}
rel = {(s, r, n): float(v) for s, r, n, v, c, _ in rows}
targets = []
for s, r, n, *_ in rows:
    if s not in targets:
        targets.append(s)
print("%-18s %-8s %6s %12s %12s %12s %8s" % ("scene", "spp", "", "new/cycles", "new/old", "old/cycles", "64/16"))
for t in targets:
    base = "head" if t.startswith("head_") else t
    for n in sorted({n for s, r, n, *_ in rows if s == t}, key=int):
        def ratio(a, b):
            return "%.3g" % (eff[a] / eff[b]) if a in eff and b in eff else "-"
        fin = "-"
        if n == hi and lo != hi and (t, "new", lo) in rel:
            fin = "%.2f" % (rel[(t, "new", hi)] / (rel[(t, "new", lo)] * int(lo) / int(hi)))
        print("%-18s %-8s %6s %12s %12s %12s %8s" % (t, n, "", ratio((t, "new", n), (base, "cycles", n)),
              ratio((t, "new", n), (t, "old", n)), ratio((t, "old", n), (base, "cycles", n)), fin))
PY
echo "(64/16: relvar at the largest spp over relvar at the smallest scaled by their spp; 1 = finite variance)"
echo "renders and results: $out/"
