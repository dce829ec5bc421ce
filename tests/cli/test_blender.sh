#!/usr/bin/env bash
# tools/blender_import_vdb.py in Debian's Blender (3.4, headless): a voxelized closed mesh
# (the unit cube of lib.sh, 1 unit = 10 mm, voxels of 0.5 mm) imported as a Volume object —
# its grids, where Blender puts its sdf = 0 surface against the mesh, a 4-spp Cycles still
# that is not black — and bad inputs refused with one line and exit 2. Needs blender and
# oiiotool (tools/setup.sh installs both; without them the test is skipped, and fails
# under CI=true). Runs in the release build only (tests/CMakeLists.txt): the sanitizers
# would watch only skinvdb's voxelize, which other tests hold.
# Usage: test_blender.sh path/to/skinvdb   (SKIN_SOURCE_DIR: the checkout, for the script)
set -u
BIN="$1"
SRC="${SKIN_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}"
. "$(dirname "$0")/../cli/lib.sh"
skin_test_init blender
SCRIPT="$SRC/tools/blender_import_vdb.py"

# blender_import ARGS...: the script in Blender; stdout and stderr in $TMP/stdout, $TMP/stderr.
blender_import() {
  blender -b --factory-startup --python-exit-code 1 --python "$SCRIPT" -- "$@" --skinvdb "$BIN" \
    >"$TMP/stdout" 2>"$TMP/stderr" </dev/null
}

# refused WHAT ARGS...: exit 2, and stderr is exactly one "blender_import_vdb: error:" line.
refused() {
  local what="$1"; shift
  blender_import "$@"
  local rc=$?
  if [ $rc -eq 2 ] && [ "$(wc -l <"$TMP/stderr")" -eq 1 ] && grep -q '^blender_import_vdb: error: ' "$TMP/stderr"; then ok
  else bad "$what: exit $rc, stderr: $(head -c 400 "$TMP/stderr")"; fi
}

if skin_require blender oiiotool; then
  skin_cube_obj >"$TMP/cube.obj"
  oiiotool --pattern constant:color=0.05,0.5,0.03 16x16 3 --chnames melanin,blend,hemoglobin -d float -o "$TMP/coef.exr"
  skin_run voxelize --mesh "$TMP/cube.obj" --coefficients "$TMP/coef.exr" --unit-mm 10 --voxel-mm 0.5 -o "$TMP/cube.vdb"

  # ------------------------------------------------------------ import, bounds, a still
  if blender_import "$TMP/cube.vdb" --json --render "$TMP/still.png" --res 64 --spp 4 && [ ! -s "$TMP/stderr" ]; then ok
  else bad "import: exit $?, stderr: $(tail -c 600 "$TMP/stderr")"; fi
  # The cube [0, 1]^3 of skinvdb's +y-up frame, 10 mm per unit, lies in Blender's +z-up
  # metres at x [0, 0.01], y [-0.01, 0], z [0, 0.01]. Its sdf is exact across the flat
  # faces, so Blender's surface lies there to rounding; the bound is a quarter voxel, not
  # one, so that losing the half-voxel shift of Blender's voxel convention fails too.
  grep '^{' "$TMP/stdout" | python3 -c '
import json, sys
d = json.loads(sys.stdin.readline())
grids = set(d["grids"])
assert {"sdf", "melanin", "blend", "hemoglobin"} <= grids, d["grids"]
assert d["unit_mm"] == 10 and d["blender_units"] == "m", d
voxel = d["voxel_mm"] / 1000
assert abs(voxel - 0.0005) < 1e-9, voxel
want = [[0.0, -0.01, 0.0], [0.01, 0.0, 0.01]]
got = d["surface_bounds"]
err = max(abs(g - w) for gs, ws in zip(got, want) for g, w in zip(gs, ws))
assert err <= voxel / 4, ("surface bounds", got, "want", want, "off by %.3g voxels" % (err / voxel))
lo, hi = d["bounds"]  # Blender'"'"'s own bounds: whole grid nodes, so they hold the surface
assert all(l <= w + 1e-9 for l, w in zip(lo, want[0])) and all(h >= w - 1e-9 for h, w in zip(hi, want[1])), d["bounds"]
' && ok || bad "import --json: $(grep '^{' "$TMP/stdout" | head -c 800)"
  # Not black: the cube covers a good part of the frame (alpha), lit (RGB over alpha).
  oiiotool --stats "$TMP/still.png" 2>&1 | awk '/Stats Avg/ {print $3, $4, $5, $6}' >"$TMP/avg"
  read -r r g b alpha <"$TMP/avg" || true
  python3 -c "
r, g, b, a = (float(x) / 255 for x in '${r:-0} ${g:-0} ${b:-0} ${alpha:-0}'.split())
assert a > 0.1, ('coverage', a)
assert min(r, g, b) / a > 0.05, ('colour over the object', r / a, g / a, b / a)
" && ok || bad "still: mean RGBA (of 255) ${r:-?} ${g:-?} ${b:-?} ${alpha:-?}"

  # ------------------------------------------------------------ bad input: one line, exit 2
  # One Blender process per refusal costs a second of start-up each: the missing file is
  # refused by a Blender of its own (the process's exit status), the others in one Blender
  # that runs the script once per file and catches its SystemExit.
  refused "missing file" "$TMP/missing.vdb"
  cp "$TMP/cube.nvdb.json" "$TMP/text.vdb"
  mkdir -p "$TMP/lone" && cp "$TMP/cube.vdb" "$TMP/lone/cube.vdb"
  head -c 5000 "$TMP/cube.vdb" >"$TMP/cut.vdb" && cp "$TMP/cube.nvdb.json" "$TMP/cut.nvdb.json"
  cat >"$TMP/refusals.py" <<'PY'
import contextlib, io, json, runpy, sys
script, skinvdb, *files = sys.argv[sys.argv.index("--") + 1:]
for path in files:
    sys.argv = ["blender", "--", path, "--skinvdb", skinvdb]
    err = io.StringIO()
    code = 0
    try:
        with contextlib.redirect_stderr(err):
            runpy.run_path(script, run_name="__main__")
    except SystemExit as e:
        code = e.code
    print(json.dumps({"file": path, "code": code, "stderr": err.getvalue()}), flush=True)
PY
  blender -b --factory-startup --python-exit-code 1 --python "$TMP/refusals.py" -- "$SCRIPT" "$BIN" \
    "$TMP/text.vdb" "$TMP/lone/cube.vdb" "$TMP/cut.vdb" >"$TMP/stdout" 2>"$TMP/stderr" </dev/null
  # Why each is refused: not an OpenVDB file; no sidecar; a truncated file (Blender itself
  # aborts on it: the script reads it with skinvdb info first).
  grep '^{' "$TMP/stdout" | python3 -c '
import json, sys
want = ["not an OpenVDB file", "no sidecar", "truncated or corrupt"]
rows = [json.loads(line) for line in sys.stdin]
assert len(rows) == len(want), rows
for row, why in zip(rows, want):
    lines = row["stderr"].splitlines()
    assert row["code"] == 2 and len(lines) == 1, row
    assert lines[0].startswith("blender_import_vdb: error: ") and why in lines[0], row
    assert row["file"].rsplit(".", 1)[0] in lines[0], ("names the file or its sidecar", row)
' && ok || bad "refusals: $(head -c 1200 "$TMP/stdout") $(tail -c 400 "$TMP/stderr")"
fi
skin_summary
