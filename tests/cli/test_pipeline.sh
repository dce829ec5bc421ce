#!/usr/bin/env bash
# The main job end to end at toy sizes (issue 8 item 5): lut build → lut forward (a known
# coefficient texture → albedo) → lut invert (fast, nearest, mlp) → edit → voxelize
# (from the coefficients, and straight from the albedo with --lut) → render in voxel, uv
# and homogeneous mode → compare → compare-modes → merge → info on every product. In the
# sanitizer build this runs the whole pipeline under ASan + UBSan. (valgrind cannot run
# skinvdb itself: libhwy, which OpenImageIO loads through libjxl, executes an instruction
# valgrind 3.19 does not know at load time; memcheck_voxel runs the voxel tests instead.)
#
# Numbers, not only exit codes (issue 17 item 3):
#   - the recovered maps against the known truth, read from `compare --channels X --json`:
#     with --albedo-scale 1 the round trip recovers melanin and hemoglobin within a tenth of
#     the truth's spread and blend (0.6 everywhere) within 0.02, and lut forward of the result
#     gives the albedo back (RMSE < 0.002); with the default (auto) scale, from the EXR and
#     from the PNG, melanin and hemoglobin beat the best constant guess (whose RMSE is the
#     truth's standard deviation) by 4x. nearest and mlp only run (their floors belong to
#     the inversion-accuracy issue);
#   - the modes against each other: pooled means per channel over the frame (the sphere fills
#     it), every render with its own seed, within 4σ (film_stats agree): voxel = uv on the
#     edited texture within 4σ + 2 % (measured at 512 spp: voxel R 1.2 % below uv with these
#     0.25 mm voxels, 2.3 % at 0.5 mm, 6.8 % at 1 mm — the voxel discretization; G and B
#     within 0.6 %), a merge of two voxel seeds (spp summed in every pixel) = uv likewise, and
#     voxel = homogeneous on a constant texture within 4σ + 1.5 % (measured at 1536 spp: voxel
#     R 1.1 % below homogeneous at 0.25 mm, 0.4 % at 0.1 mm, 1.8 % at 0.5 mm; G, B within
#     0.3 %: the discretization again). At 96 spp σ is about 1 % (R) to 1.6 % (B), so these
#     checks fail a bias beyond ~6 % (test_voxel_render and test_uv hold the 3 % power);
#   - compare's numbers: the RMSE of two independent renders squares to the films' own noise
#     (their variance AOVs) within a factor 2 either way; a file against itself: RMSE 0, SSIM 1.
# The statistical renders take skin_spp (divided by SKIN_TEST_SPP_DIVISOR under the sanitizers).
# Usage: test_pipeline.sh path/to/skinvdb   (SKIN_SOURCE_DIR: the checkout; SKIN_FILM_STATS:
# tests/cli/film_stats; needs python3 and oiiotool: skipped without them, failed under CI)
set -u
BIN="$1"
SRC="${SKIN_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}"
FS="${SKIN_FILM_STATS:-}"
. "$(dirname "$0")/lib.sh"
skin_test_init pipeline
run() { skin_run "$@"; }
if ! skin_require python3 oiiotool; then skin_summary; exit $?; fi
[ -x "$FS" ] || { bad "SKIN_FILM_STATS ('$FS') is not the film_stats helper"; skin_summary; exit 1; }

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
# The truth's standard deviation per channel: the RMSE of the best constant guess (its mean).
with open(f"{out}/truth_sd.txt", "w") as f:
    for c, name in enumerate(("melanin", "blend", "hemoglobin")):
        x = [p[c] for p in rows]
        m = sum(x) / len(x)
        f.write("%s %.9g\n" % (name, math.sqrt(sum((t - m) ** 2 for t in x) / len(x))))
PY
oiiotool "$TMP/truth.pfm" --chnames melanin,blend,hemoglobin -d float -o "$TMP/truth.exr" || bad "oiiotool truth.exr"

# ------------------------------------------------------------ the table and the inversion
run lut build --melanin-bins 11 --blend-bins 3 --hemoglobin-bins 11 --paths 4000 -o "$TMP/small.lut"
run lut info "$TMP/small.lut" --json
run info "$TMP/small.lut"
run lut forward --lut "$TMP/small.lut" "$TMP/truth.exr" -o "$TMP/albedo.png"
run lut forward --lut "$TMP/small.lut" "$TMP/truth.exr" -o "$TMP/albedo.exr"
run lut invert --lut "$TMP/small.lut" "$TMP/albedo.exr" -o "$TMP/coef.exr" --residual "$TMP/residual.exr" --json
cp "$TMP/stdout" "$TMP/invert.json"
run lut invert --lut "$TMP/small.lut" "$TMP/albedo.png" -o "$TMP/coef_png.exr"
run lut invert --lut "$TMP/small.lut" "$TMP/albedo.exr" -o "$TMP/coef_exact.exr" --albedo-scale 1
run lut invert --lut "$TMP/small.lut" "$TMP/albedo.png" -o "$TMP/coef_nearest.exr" --method nearest
run lut invert --lut "$TMP/small.lut" "$TMP/albedo.exr" -o "$TMP/coef_fast.exr" --method fast \
  --gamut-mask "$TMP/gamut.exr" --uncertainty "$TMP/uncertainty.exr"
"$BIN" info "$TMP/gamut.exr" 2>/dev/null | grep -q "channel gamut  *min 0, max [0-2]" && ok || bad "lut invert --gamut-mask: no gamut channel of codes 0-2"
"$BIN" info "$TMP/uncertainty.exr" 2>/dev/null | grep -q "skinvdb_uncertainty_de00 = 0.5" && ok || bad "lut invert --uncertainty: no ΔE00 0.5 attribute"
[ "$("$BIN" info "$TMP/uncertainty.exr" 2>/dev/null | grep -c "channel \(melanin\|blend\|hemoglobin\) ")" -eq 3 ] && ok ||
  bad "lut invert --uncertainty: not the three coefficient channels"
run lut invert --lut "$TMP/small.lut" "$TMP/albedo.png" -o "$TMP/coef_mlp.exr" --method mlp \
  --mlp "$SRC/lut/skin_mlp.bin"
run lut train-mlp --lut "$TMP/small.lut" -o "$TMP/small_mlp.bin" --seed 1 --hidden 8 --epochs 2
# the joint method's options out of range: one line naming the option, no output file
for bad_opt in "--method joint2" "--blend-cells 0" "--field-weight -1" "--blend-smooth nan" "--blend-prior 1.5"; do
  # shellcheck disable=SC2086 # the option and its value are two words
  skin_refuse --grep "${bad_opt%% *}" --absent "$TMP/coef_bad.exr" -- lut invert --lut "$TMP/small.lut" "$TMP/albedo.png" \
    -o "$TMP/coef_bad.exr" $bad_opt
done
run info "$TMP/coef.exr"

# ------------------------------------------------------------ the recovered maps against the truth
# metric A B KEY [compare options]: compare's KEY from --json (empty when compare fails).
metric() {
  local a="$1" b="$2" key="$3"; shift 3
  "$BIN" compare "$a" "$b" "$@" --json 2>/dev/null | python3 -c "import json,sys; print(json.load(sys.stdin)['$key'])" 2>/dev/null
}
sd() { sed -n "s/^$1 //p" "$TMP/truth_sd.txt"; }
# at_most WHAT VALUE BOUND: one check, VALUE <= BOUND (both numbers), the figures on stderr.
at_most() {
  echo "  $1: $2 (at most $3)" >&2
  python3 -c 'import sys; sys.exit(0 if float(sys.argv[1]) <= float(sys.argv[2]) else 1)' "$2" "$3" 2>/dev/null \
    && ok || bad "$1: '$2' is not at most $3"
}
for ch in melanin hemoglobin; do
  at_most "--albedo-scale 1: $ch RMSE against the truth" "$(metric "$TMP/coef_exact.exr" "$TMP/truth.exr" rmse --channels $ch)" \
    "$(python3 -c "print(0.1 * $(sd $ch))")"
  at_most "auto scale, albedo.exr: $ch RMSE (a constant guess: $(sd $ch))" \
    "$(metric "$TMP/coef.exr" "$TMP/truth.exr" rmse --channels $ch)" "$(python3 -c "print(0.25 * $(sd $ch))")"
  at_most "auto scale, albedo.png: $ch RMSE (a constant guess: $(sd $ch))" \
    "$(metric "$TMP/coef_png.exr" "$TMP/truth.exr" rmse --channels $ch)" "$(python3 -c "print(0.25 * $(sd $ch))")"
done
at_most "--albedo-scale 1: blend RMSE against the truth (0.6 everywhere)" \
  "$(metric "$TMP/coef_exact.exr" "$TMP/truth.exr" rmse --channels blend)" 0.02
run lut forward --lut "$TMP/small.lut" "$TMP/coef_exact.exr" -o "$TMP/albedo_back.exr"
at_most "colour round trip: lut forward of the recovered map against albedo.exr, RMSE" \
  "$(metric "$TMP/albedo_back.exr" "$TMP/albedo.exr" rmse)" 0.002
echo "  reported, not asserted: the auto albedo scale $(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["albedo_scale"])' "$TMP/invert.json");" \
  "auto-scale blend RMSE $(metric "$TMP/coef.exr" "$TMP/truth.exr" rmse --channels blend)" >&2

# ------------------------------------------------------------ edits
run edit "$TMP/coef.exr" --tan 2 --freckles 5 --seed 1 --flush 1.5 --thickness-mm 0.12 -o "$TMP/coef_edited.exr"
oiiotool --create 32x16 4 --box:color=0.1,0.1,0.4,1:fill=1 4,4,12,10 -d uint8 -o "$TMP/ink.png" || bad "oiiotool ink.png"
run edit "$TMP/coef.exr" --tattoo "$TMP/ink.png" -o "$TMP/coef_tattoo.exr"

# ------------------------------------------------------------ grids
VOX=(--unit-mm 10 --voxel-mm 0.25 --dermis-depth-mm 1)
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
run info "$TMP/voxel.exr"

# ------------------------------------------------------------ the modes against each other
# The sphere fills a 16 x 16 frame under a white sky; every render has its own seed.
cat >"$TMP/modes.json" <<JSON
{"unit_mm": 10,
 "camera": {"from": [0, 0, 5], "to": [0, 0, 0], "fov": 16, "resolution": [16, 16]},
 "lights": [{"type": "background", "radiance": [1, 1, 1]}],
 "objects": [{"type": "skin", "mesh": "sphere.obj", "mode": "voxel", "thickness_mm": 0.12, "dermis_depth_mm": 1,
              "coefficients": "coef_edited.exr", "volume": "sphere.nvdb"}],
 "integrator": {"spp": 1, "seed": 1}}
JSON
SPP=$(skin_spp 96)
R=(--spp "$SPP" --no-png --threads 1) # a 16 x 16 frame is one tile: a second thread would only wait
# agree A B [film_stats options]: one check, pooled means per channel within 4σ (+ options).
agree() {
  local a="$1" b="$2"; shift 2
  if "$FS" agree "$a" "$b" "$@" >"$TMP/agree" 2>&1; then ok; echo "  $(basename "$a") vs $(basename "$b"):" >&2; sed 's/^/    /' "$TMP/agree" >&2
  else bad "$(basename "$a") vs $(basename "$b") $*: $(cat "$TMP/agree")"; fi
}
run render "$TMP/modes.json" --mode voxel --seed 11 -o "$TMP/m_voxel.exr" "${R[@]}"
run render "$TMP/modes.json" --mode uv --seed 12 -o "$TMP/m_uv.exr" "${R[@]}"
run render "$TMP/modes.json" --mode voxel --seed 13 -o "$TMP/m_voxel13.exr" "${R[@]}"
agree "$TMP/m_voxel.exr" "$TMP/m_uv.exr" --bias 0.02
run merge "$TMP/m_voxel.exr" "$TMP/m_voxel13.exr" -o "$TMP/merged.exr"
"$FS" info "$TMP/merged.exr" | grep -q "^spp $((2 * SPP)) samples $((2 * SPP))\.\.$((2 * SPP)) " && ok \
  || bad "merged.exr: not $((2 * SPP)) spp in every pixel: $("$FS" info "$TMP/merged.exr" 2>&1)"
agree "$TMP/merged.exr" "$TMP/m_uv.exr" --bias 0.02

# Voxel = homogeneous on a constant texture of the scene's fractions.
oiiotool --pattern constant:color=0.05,0.6,0.03 16x8 3 --chnames melanin,blend,hemoglobin -d float -o "$TMP/const.exr" \
  || bad "oiiotool const.exr"
run voxelize --mesh "$TMP/sphere.obj" --coefficients "$TMP/const.exr" "${VOX[@]}" -o "$TMP/const.vdb"
sed -e 's/"coefficients": "coef_edited.exr", "volume": "sphere.nvdb"/"melanin": 0.05, "blend": 0.6, "hemoglobin": 0.03, "volume": "const.nvdb"/' \
  -e 's/"thickness_mm": 0.12/"thickness_mm": 0.1/' "$TMP/modes.json" >"$TMP/const.json"
run render "$TMP/const.json" --mode voxel --seed 21 -o "$TMP/c_voxel.exr" "${R[@]}"
run render "$TMP/const.json" --mode homogeneous --seed 22 -o "$TMP/c_homogeneous.exr" "${R[@]}"
agree "$TMP/c_voxel.exr" "$TMP/c_homogeneous.exr" --bias 0.015

# compare's numbers: two independent renders differ by their noise; a file from itself by nothing.
"$BIN" compare "$TMP/m_voxel.exr" "$TMP/m_uv.exr" --json >"$TMP/cmp.json" 2>"$TMP/cmp.err" && ok || bad "compare: $(cat "$TMP/cmp.err")"
va=$("$FS" info "$TMP/m_voxel.exr" | sed 's/.* variance //')
vb=$("$FS" info "$TMP/m_uv.exr" | sed 's/.* variance //')
python3 - "$TMP/cmp.json" "$va" "$vb" <<'PY' && ok || bad "compare's numbers do not fit the renders' noise"
import json, sys
d = json.load(open(sys.argv[1]))
noise = float(sys.argv[2]) + float(sys.argv[3])
ratio = d["rmse"] ** 2 / noise
print("  compare m_voxel m_uv: RMSE %.5f; RMSE^2 / (variance a + variance b) = %.3f" % (d["rmse"], ratio), file=sys.stderr)
assert d["values"] == 16 * 16 * 3 and 0.5 <= ratio <= 2.0, (d, noise)
assert d["relative_mse"] > 0 and d["mean_abs"] <= d["rmse"] <= d["max_abs"] and -1 <= d["ssim"] < 1 and d["psnr"] > 0, d
PY
"$BIN" compare "$TMP/m_uv.exr" "$TMP/m_uv.exr" --json >"$TMP/self.json" 2>&1
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["rmse"] == 0 and d["max_abs"] == 0 and d["ssim"] == 1 and d["psnr"] is None, d' \
  "$TMP/self.json" && ok || bad "compare of a file with itself: $(cat "$TMP/self.json")"

skin_summary
