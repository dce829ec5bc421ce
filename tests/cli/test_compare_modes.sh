#!/usr/bin/env bash
# skinvdb compare-modes end to end on tiny scenes (a few seconds):
#   - the same mode twice at the same seed gives identical images (RMSE 0, PSNR +inf as
#     null, SSIM 1) and its equal-spp image equals `skinvdb render` at that spp and seed
#     (the progressive passes add up to the plain render, bit for bit);
#   - voxel against homogeneous on a constant-coefficient voxelized sphere, with a
#     reference: report.json has every key with finite metrics and convergence series,
#     report.html references only files that exist, --json prints the report; and the
#     numbers say what they should (issue 17 item 4): the homogeneous image agrees with the
#     voxel reference (seed + 1, independent) in pooled means per channel over the sphere's
#     pixels within 4σ + 1.5 % (film_stats agree; measured at 1024 spp: voxel R 0.9 % below
#     homogeneous with these 0.5 mm voxels, G and B within 0.2 %; σ about 1.1 % at these spp,
#     so a bias beyond ~6 % fails — test_voxel_render holds the 3 % power), the voxel image
#     within 4σ (same mode: the noise alone), their relative MSEs against the reference agree
#     within a factor 1.5, and
#     each convergence series falls: by at least 10 % at every doubling of spp, to under
#     half its 1-spp value at the end;
#   - bad input (missing scene, bad --modes, --spp 0, ...) exits 2 with one error line and
#     leaves the output folder empty.
# Usage: test_compare_modes.sh path/to/skinvdb   (SKIN_FILM_STATS: tests/cli/film_stats; needs
# python3, and oiiotool for the voxel part: skipped without them, failed under CI)
set -u
BIN="$1"
FS="${SKIN_FILM_STATS:-}"
. "$(dirname "$0")/lib.sh"
skin_test_init compare_modes
if ! skin_require python3; then skin_summary; exit $?; fi

# expect_error FRAGMENT -- ARGS...: exit 2, one error line containing FRAGMENT, empty stdout,
# nothing in $TMP/bad (the -o folder of every bad call).
expect_error() {
  local fragment="$1"; shift
  [ "$1" = "--" ] && shift
  skin_refuse --grep "$fragment" --clean "$TMP/bad" -- "$@"
}

# A 24 x 24 homogeneous skin sphere under a sky and a sun.
cat >"$TMP/tiny.json" <<'JSON'
{
  "unit_mm": 10.0,
  "camera": {"from": [0, 0, 6], "to": [0, 0, 0], "fov": 25, "resolution": [24, 24]},
  "lights": [
    {"type": "background", "radiance": [0.3, 0.3, 0.3]},
    {"type": "directional", "direction": [-0.5, -0.6, -0.6], "irradiance": [2, 2, 2]}
  ],
  "objects": [{"type": "skin", "sphere": {"center": [0, 0, 0], "radius": 1, "subdivisions": 24}}],
  "integrator": {"spp": 4, "seed": 7}
}
JSON

# ------------------------------------------------------------ help
"$BIN" help compare-modes >"$TMP/help" 2>&1 && grep -q -- '--reference-spp' "$TMP/help" && ok || bad "help compare-modes"
"$BIN" help | grep -q 'compare-modes' && ok || bad "help does not list compare-modes"

# ------------------------------------------------------------ the same mode twice
"$BIN" compare-modes "$TMP/tiny.json" --modes homogeneous,homogeneous --spp 4 --time 0.05 --threads 2 \
  -o "$TMP/same" >"$TMP/same.out" 2>"$TMP/same.err" && ok || bad "same-mode run: $(cat "$TMP/same.err")"
grep -q "report: $TMP/same/report.html" "$TMP/same.out" && ok || bad "same-mode run does not print the report's path"
python3 - "$TMP/same/report.json" <<'PY' && ok || bad "same mode twice is not identical"
import json, sys
d = json.load(open(sys.argv[1]))
c = {x["name"]: x for x in d["comparisons"]}
e = c["equal_spp"]
assert e["rmse"] == 0.0 and e["max_abs"] == 0.0 and e["psnr"] is None and e["ssim"] == 1.0 and e["identical"], e
assert d["modes"] == ["homogeneous", "homogeneous"] and d["seed"] == 7 and d["spp"] == 4
names = [r["name"] for r in d["renders"]]
assert names == ["homogeneous_1_spp", "homogeneous_2_spp", "homogeneous_1_time", "homogeneous_2_time"], names
assert all(r["spp"] >= 1 for r in d["renders"]) and d["renders"][0]["spp"] == 4
PY
# The equal-spp image is `render --spp 4` at the same seed.
"$BIN" render "$TMP/tiny.json" --spp 4 --threads 1 --no-png -o "$TMP/plain.exr" >/dev/null 2>&1 && ok || bad "plain render"
"$BIN" compare "$TMP/same/homogeneous_1_spp.exr" "$TMP/plain.exr" --json >"$TMP/cmp.json" 2>&1 && ok || bad "compare: $(cat "$TMP/cmp.json")"
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert d['max_abs'] == 0.0, d" "$TMP/cmp.json" && ok \
  || bad "progressive equal-spp image differs from render --spp 4"

# ------------------------------------------------------------ voxel against homogeneous
if skin_require oiiotool; then
  python3 - "$TMP/sphere.obj" <<'PY'
import math, sys
bands, lon = 24, 48
with open(sys.argv[1], "w") as f:
    for i in range(bands + 1):
        for j in range(lon + 1):
            th, ph = math.pi * i / bands, 2 * math.pi * j / lon
            f.write("v %.9f %.9f %.9f\nvt %.9f %.9f\n" % (math.sin(th) * math.sin(ph), math.cos(th),
                    -math.sin(th) * math.cos(ph), j / lon, 1 - i / bands))
    for i in range(bands):
        for j in range(lon):
            a = i * (lon + 1) + j + 1
            b, c = a + 1, a + lon + 1
            d = c + 1
            if i > 0:
                f.write("f %d/%d %d/%d %d/%d\n" % (a, a, b, b, c, c))
            if i < bands - 1:
                f.write("f %d/%d %d/%d %d/%d\n" % (b, b, d, d, c, c))
PY
  oiiotool --pattern constant:color=0.05,0.6,0.03 16x8 3 --chnames melanin,blend,hemoglobin -d float -o "$TMP/coef.exr"
  "$BIN" voxelize --mesh "$TMP/sphere.obj" --coefficients "$TMP/coef.exr" --unit-mm 10 --voxel-mm 0.5 \
    -o "$TMP/sphere.vdb" >/dev/null 2>"$TMP/vox.err" && ok || bad "voxelize: $(cat "$TMP/vox.err")"
  cat >"$TMP/voxel.json" <<'JSON'
{
  "unit_mm": 10.0,
  "camera": {"from": [0, 0, 6], "to": [0, 0, 0], "fov": 25, "resolution": [24, 24]},
  "lights": [{"type": "background", "radiance": [1, 1, 1]}],
  "objects": [{"type": "skin", "mesh": "sphere.obj", "mode": "voxel", "volume": "sphere.nvdb",
               "melanin": 0.05, "blend": 0.6, "hemoglobin": 0.03}],
  "integrator": {"spp": 4, "seed": 3}
}
JSON
  SPP=$(skin_spp 32)
  REF=$(skin_spp 64)
  "$BIN" compare-modes "$TMP/voxel.json" --modes voxel,homogeneous --spp "$SPP" --time 0.2 --reference-spp "$REF" \
    --threads 2 -o "$TMP/vh" --json >"$TMP/vh.json" 2>"$TMP/vh.err" && ok || bad "voxel,homogeneous run: $(cat "$TMP/vh.err")"
  cmp -s "$TMP/vh.json" "$TMP/vh/report.json" && ok || bad "--json output differs from report.json"
  python3 - "$TMP/vh/report.json" "$TMP/vh" "$SPP" "$REF" <<'PY' && ok || bad "voxel,homogeneous report.json keys or values"
import json, math, os, sys
d = json.load(open(sys.argv[1]))
out = sys.argv[2]
for k in ("scene", "modes", "width", "height", "seed", "estimator", "spp", "time_seconds", "reference_spp",
          "renders", "comparisons", "ratios", "convergence", "files", "difference_scale"):
    assert k in d, k
spp, ref = int(sys.argv[3]), int(sys.argv[4])
assert d["modes"] == ["voxel", "homogeneous"] and d["reference_spp"] == ref and d["time_seconds"] == 0.2
kinds = [(r["name"], r["kind"], r["mode"]) for r in d["renders"]]
assert kinds == [("voxel_spp", "equal_spp", "voxel"), ("homogeneous_spp", "equal_spp", "homogeneous"),
                 ("voxel_time", "equal_time", "voxel"), ("homogeneous_time", "equal_time", "homogeneous"),
                 ("reference", "reference", "voxel")], kinds
for r in d["renders"]:
    for k in ("spp", "seconds", "samples_per_second", "events_per_second", "null_collision_ratio", "lookups",
              "peak_rss_mib", "build_seconds", "real_collisions", "null_collisions"):
        assert r[k] is not None and math.isfinite(r[k]), (r["name"], k, r[k])
    assert r["spp"] >= 1 and r["seconds"] > 0 and 0 <= r["null_collision_ratio"] < 1 and r["peak_rss_mib"] > 0
    assert os.path.isfile(os.path.join(out, r["exr"])) and os.path.isfile(os.path.join(out, r["png"]))
assert d["renders"][0]["spp"] == spp and d["renders"][1]["spp"] == spp and d["renders"][4]["spp"] == ref
assert d["renders"][0]["seed"] == 3 and d["renders"][4]["seed"] == 4
assert d["renders"][0]["lookups"] > 0 and d["renders"][0]["null_collisions"] > 0
names = [c["name"] for c in d["comparisons"]]
assert names == ["equal_spp", "equal_time", "voxel_spp_vs_reference", "homogeneous_spp_vs_reference",
                 "voxel_time_vs_reference", "homogeneous_time_vs_reference"], names
for c in d["comparisons"]:
    for k in ("rmse", "relative_mse", "psnr", "ssim", "mean_abs", "max_abs"):
        assert c[k] is not None and math.isfinite(c[k]), (c["name"], k)
    assert c["rmse"] > 0 and -1 <= c["ssim"] <= 1 and not c["identical"]
for k in ("time_per_spp_b_over_a", "samples_per_second_a_over_b", "events_per_second_a_over_b",
          "equal_time_relative_mse_b_over_a"):
    assert d["ratios"][k] is not None and d["ratios"][k] > 0, k
assert [s["mode"] for s in d["convergence"]] == ["voxel", "homogeneous"]
for s in d["convergence"]:
    assert s["against"] == "reference" and len(s["points"]) >= 3
    spp = [p["spp"] for p in s["points"]]
    # doubling from 1, cut short where the time budget ends a chunk, through --spp
    assert spp[0] == 1 and 4 in spp and all(b > a and b <= 2 * a for a, b in zip(spp, spp[1:])), spp
    secs = [p["seconds"] for p in s["points"]]
    assert all(b > a for a, b in zip(secs, secs[1:]))
    assert all(math.isfinite(p["relative_mse"]) and p["relative_mse"] > 0 and p["rmse"] > 0 for p in s["points"])
for f in d["files"].values():
    assert os.path.isfile(os.path.join(out, f)), f
PY
  # The numbers: voxel and homogeneous are one medium here (a constant texture of the scene's
  # fractions), so against the independent voxel reference both are noise only.
  for img in homogeneous_spp:0.015 voxel_spp:0; do
    bias="${img#*:}" img="${img%:*}"
    if "$FS" agree "$TMP/vh/$img.exr" "$TMP/vh/reference.exr" --mask depth --bias "$bias" >"$TMP/agree" 2>&1; then
      ok; echo "  $img vs reference:" >&2; sed 's/^/    /' "$TMP/agree" >&2
    else bad "$img.exr vs reference.exr (pooled means over the sphere, 4 sigma): $(cat "$TMP/agree")"; fi
  done
  python3 - "$TMP/vh/report.json" <<'PY' && ok || bad "compare-modes: relative MSEs or convergence series not as noise predicts"
import json, sys
d = json.load(open(sys.argv[1]))
c = {x["name"]: x for x in d["comparisons"]}
hom, vox = c["homogeneous_spp_vs_reference"]["relative_mse"], c["voxel_spp_vs_reference"]["relative_mse"]
print("  relative MSE against the reference: homogeneous %.4f, voxel %.4f (ratio %.3f)" % (hom, vox, hom / vox),
      file=sys.stderr)
assert 1 / 1.5 <= hom / vox <= 1.5, (hom, vox)
for s in d["convergence"]:
    p = s["points"]
    print("  convergence %s: %s" % (s["mode"], ", ".join("%d spp %.4f" % (q["spp"], q["relative_mse"]) for q in p)),
          file=sys.stderr)
    # Each series is against one finite-spp reference of voxel mode, so its relative MSE
    # levels off at the reference's own noise plus the modes' voxel-size difference (up to
    # 1.5 %, above): it must fall by a tenth per doubling while far above that floor (below
    # 8 spp), and never rise beyond the noise after (measured under ASan: homogeneous 0.0872
    # at 32 spp, 0.0831 at 64).
    for a, b in zip(p, p[1:]):
        if b["spp"] >= 2 * a["spp"] and a["spp"] < 8:
            assert b["relative_mse"] <= 0.9 * a["relative_mse"], (s["mode"], a, b)
        else:  # at the floor, or a chunk cut short by the time budget
            assert b["relative_mse"] <= 1.1 * a["relative_mse"], (s["mode"], a, b)
    assert p[-1]["relative_mse"] <= 0.5 * p[0]["relative_mse"], (s["mode"], p)
PY
  python3 - "$TMP/vh/report.html" <<'PY' && ok || bad "report.html references missing or external files"
import os, re, sys
path = sys.argv[1]
html = open(path).read()
refs = re.findall(r'(?:src|href)="([^"]*)"', html)
assert any(r.endswith(".png") for r in refs) and "<svg" in html and "<polyline" in html
for r in refs:
    assert "://" not in r and not r.startswith("/"), r
    assert os.path.isfile(os.path.join(os.path.dirname(path), r)), r
assert "<script" not in html
PY
  "$BIN" info "$TMP/vh/difference.exr" --json >"$TMP/diff.json" 2>/dev/null \
    && python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert {c['name'] for c in d['channels']} == {'R','G','B','Y'}, d" "$TMP/diff.json" \
    && ok || bad "difference.exr lacks R, G, B, Y"
  # a scene whose skin has no volume cannot run in voxel mode
  expect_error "volume" -- compare-modes "$TMP/tiny.json" --modes voxel,homogeneous -o "$TMP/bad"
fi

# ------------------------------------------------------------ bad input
expect_error "no such file" -- compare-modes "$TMP/missing.json" -o "$TMP/bad"
expect_error "--modes" -- compare-modes "$TMP/tiny.json" --modes voxel,foo -o "$TMP/bad"
expect_error "--modes" -- compare-modes "$TMP/tiny.json" --modes voxel -o "$TMP/bad"
expect_error "--modes" -- compare-modes "$TMP/tiny.json" --modes voxel,uv,homogeneous -o "$TMP/bad"
expect_error "--spp" -- compare-modes "$TMP/tiny.json" --spp 0 -o "$TMP/bad"
expect_error "--reference-spp" -- compare-modes "$TMP/tiny.json" --reference-spp 0 -o "$TMP/bad"
expect_error "--time" -- compare-modes "$TMP/tiny.json" --time -1 -o "$TMP/bad"
expect_error "-o" -- compare-modes "$TMP/tiny.json"
expect_error "does not exist" -- compare-modes "$TMP/tiny.json" -o "$TMP/nowhere/out"
[ -e "$TMP/nowhere" ] && bad "created the missing parent" || ok
touch "$TMP/afile"
expect_error "not a folder" -- compare-modes "$TMP/tiny.json" -o "$TMP/afile"
expect_error "unknown option" -- compare-modes "$TMP/tiny.json" --frobnicate -o "$TMP/bad"

skin_summary
