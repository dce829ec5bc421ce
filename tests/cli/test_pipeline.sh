#!/usr/bin/env bash
# The main job end to end at toy sizes (issue 8 item 5): lut build → lut forward (a known
# coefficient texture → albedo) → lut invert (fast, nearest, mlp) → edit → voxelize
# (from the coefficients, and straight from the albedo with --lut) → render in voxel, uv
# and homogeneous mode → compare → compare-modes → merge → info on every product. In the
# sanitizer build this runs the whole pipeline under ASan + UBSan. (valgrind cannot run
# skinvdb itself: libhwy, which OpenImageIO loads through libjxl, executes an instruction
# valgrind 3.19 does not know at load time; memcheck_voxel runs the voxel tests instead.)
# Usage: test_pipeline.sh path/to/skinvdb   (SKIN_SOURCE_DIR: the checkout)
set -u
BIN="$1"
SRC="${SKIN_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}"
. "$(dirname "$0")/lib.sh"
skin_test_init pipeline
run() { skin_run "$@"; }

# ------------------------------------------------------------ inputs: a UV sphere and a texture
python3 - "$TMP" <<'PY'
import math, struct, sys
out = sys.argv[1]
bands, lon = 16, 32
with open(f"{out}/sphere.obj", "w") as f:
    for i in range(bands + 1):
        for j in range(lon + 1):
            th, ph = math.pi * i / bands, 2 * math.pi * j / lon
            f.write("v %.9f %.9f %.9f\nvt %.9f %.9f\n" % (math.sin(th) * math.sin(ph), math.cos(th),
                    -math.sin(th) * math.cos(ph), j / lon, 1 - i / bands))
    for i in range(bands):
        for j in range(lon):
            a = i * (lon + 1) + j + 1
            b, c = a + 1, a + lon + 1
            if i > 0:
                f.write("f %d/%d %d/%d %d/%d\n" % (a, a, b, b, c, c))
            if i < bands - 1:
                f.write("f %d/%d %d/%d %d/%d\n" % (b, b, c + 1, c + 1, c, c))
w, h = 32, 16
rows = []
for y in range(h):
    for x in range(w):
        u, v = (x + 0.5) / w, (y + 0.5) / h
        spot = 0.15 if (x - 10) ** 2 + (y - 8) ** 2 < 9 else 0.0
        rows.append((0.02 + 0.08 * v + spot, 0.6, 0.01 + 0.05 * u))
with open(f"{out}/truth.pfm", "wb") as f:
    f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
    f.write(b"".join(struct.pack("<3f", *p) for p in rows))
PY
oiiotool "$TMP/truth.pfm" --chnames melanin,blend,hemoglobin -d float -o "$TMP/truth.exr" || bad "oiiotool truth.exr"

# ------------------------------------------------------------ the table and the inversion
run lut build --melanin-bins 11 --blend-bins 3 --hemoglobin-bins 11 --paths 4000 -o "$TMP/small.lut"
run lut info "$TMP/small.lut" --json
run info "$TMP/small.lut"
run lut forward --lut "$TMP/small.lut" "$TMP/truth.exr" -o "$TMP/albedo.png"
run lut forward --lut "$TMP/small.lut" "$TMP/truth.exr" -o "$TMP/albedo.exr"
run lut invert --lut "$TMP/small.lut" "$TMP/albedo.exr" -o "$TMP/coef.exr" --residual "$TMP/residual.exr" --json
run lut invert --lut "$TMP/small.lut" "$TMP/albedo.png" -o "$TMP/coef_nearest.exr" --method nearest
run lut invert --lut "$TMP/small.lut" "$TMP/albedo.png" -o "$TMP/coef_mlp.exr" --method mlp \
  --mlp "$SRC/lut/skin_mlp.bin"
run lut train-mlp --lut "$TMP/small.lut" -o "$TMP/small_mlp.bin" --seed 1 --hidden 8 --epochs 2
run info "$TMP/coef.exr"

# ------------------------------------------------------------ edits
run edit "$TMP/coef.exr" --tan 2 --freckles 5 --seed 1 --flush 1.5 --thickness-mm 0.12 -o "$TMP/coef_edited.exr"
oiiotool --create 32x16 4 --box:color=0.1,0.1,0.4,1:fill=1 4,4,12,10 -d uint8 -o "$TMP/ink.png" || bad "oiiotool ink.png"
run edit "$TMP/coef.exr" --tattoo "$TMP/ink.png" -o "$TMP/coef_tattoo.exr"

# ------------------------------------------------------------ grids
VOX=(--unit-mm 10 --voxel-mm 0.5 --dermis-depth-mm 1)
run voxelize --mesh "$TMP/sphere.obj" --coefficients "$TMP/coef_edited.exr" "${VOX[@]}" -o "$TMP/sphere.vdb" --json
run voxelize --mesh "$TMP/sphere.obj" --albedo "$TMP/albedo.png" --lut "$TMP/small.lut" "${VOX[@]}" -o "$TMP/from_albedo.vdb"
run voxelize --mesh "$TMP/sphere.obj" --coefficients "$TMP/coef_tattoo.exr" "${VOX[@]}" -o "$TMP/tattoo.vdb"
run info "$TMP/sphere.vdb"
run info "$TMP/sphere.nvdb" --json

# ------------------------------------------------------------ renders and comparisons
cat >"$TMP/scene.json" <<JSON
{"unit_mm": 10,
 "camera": {"from": [0, 0.5, 5], "to": [0, 0, 0], "fov": 30, "resolution": [12, 12]},
 "lights": [{"type": "background", "radiance": [0.3, 0.3, 0.3]},
            {"type": "directional", "direction": [-0.5, -0.6, -0.6], "irradiance": [2, 2, 2]}],
 "objects": [{"type": "skin", "mesh": "sphere.obj", "mode": "voxel", "thickness_mm": 0.12,
              "coefficients": "coef_edited.exr", "volume": "sphere.nvdb"}],
 "integrator": {"spp": 2, "seed": 3}}
JSON
run render "$TMP/scene.json" -o "$TMP/voxel.exr"
run render "$TMP/scene.json" -o "$TMP/uv.exr" --mode uv
run render "$TMP/scene.json" -o "$TMP/homogeneous.exr" --mode homogeneous --estimator hero
run render "$TMP/scene.json" -o "$TMP/global.exr" --majorant global --estimator per-channel
run compare "$TMP/voxel.exr" "$TMP/uv.exr" --heatmap "$TMP/heat.png" --json
run compare-modes "$TMP/scene.json" --spp 1 --reference-spp 2 -o "$TMP/modes"
[ -s "$TMP/modes/report.json" ] && [ -s "$TMP/modes/report.html" ] && ok || bad "compare-modes wrote no report"
run render "$TMP/scene.json" -o "$TMP/voxel_seed4.exr" --seed 4
run merge "$TMP/voxel.exr" "$TMP/voxel_seed4.exr" -o "$TMP/merged.exr"
run info "$TMP/voxel.exr"

skin_summary
