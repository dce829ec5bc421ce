#!/usr/bin/env bash
# `skinvdb lut build` / `lut info` / `info FILE.lut` (SPEC §7, §8): a small table is
# built and described (text and --json, values checked against the settings given);
# bad input exits 2 with exactly one "skinvdb: error: " line, nothing on stdout, and
# no .lut or temporary left behind.
# Usage: test_lut_cli.sh path/to/skinvdb
set -u
BIN="$1"
. "$(dirname "$0")/../cli/lib.sh"
skin_test_init cli_lut out

# expect_error ARGS...: exit 2, one error line, empty stdout, $TMP/out still empty.
expect_error() { skin_refuse --clean "$TMP/out" -- "$@"; }

SMALL=(--melanin-bins 5 --blend-bins 2 --hemoglobin-bins 4 --paths 3000 --seed 3 --threads 2)

# ------------------------------------------------------------ build and describe
if "$BIN" lut build -o "$TMP/small.lut" "${SMALL[@]}" --hemoglobin-range 0,0.5 --spacing sqrt \
     --thickness-mm 0.08 --roughness 0.3 --distribution ggx --oxygenation 0.6 --json >"$TMP/build.json" 2>"$TMP/stderr"; then
  ok
else
  bad "lut build: $(cat "$TMP/stderr")"
fi
[ -s "$TMP/small.lut" ] && ok || bad "lut build wrote no file"
# 208-byte header + 24 bytes per entry
[ "$(stat -c %s "$TMP/small.lut")" -eq $((208 + 24 * 40)) ] && ok || bad "small.lut has the wrong size"
"$BIN" lut info "$TMP/small.lut" --json >"$TMP/info.json" 2>"$TMP/stderr" && ok || bad "lut info --json: $(cat "$TMP/stderr")"
"$BIN" info "$TMP/small.lut" --json >"$TMP/info2.json" 2>"$TMP/stderr" && ok || bad "info FILE.lut --json: $(cat "$TMP/stderr")"
"$BIN" lut info "$TMP/small.lut" >"$TMP/info.txt" 2>"$TMP/stderr" && ok || bad "lut info: $(cat "$TMP/stderr")"
grep -q 'hemoglobin *4 nodes over \[0, 0.5\], sqrt spacing' "$TMP/info.txt" && ok || bad "lut info text: $(cat "$TMP/info.txt")"
grep -q 'stderr max' "$TMP/info.txt" && ok || bad "lut info has no stderr column"
if skin_require python3; then
  python3 - "$TMP/build.json" "$TMP/info.json" "$TMP/info2.json" <<'PY' && ok || bad "lut --json summaries wrong"
import json, sys
build, info, info2 = (json.load(open(p)) for p in sys.argv[1:4])
for d in (build, info, info2):
    assert d["format"] == "lut" and d["format_version"] == 1 and d["entries"] == 40, d
    ax = d["axes"]
    assert ax["melanin"]["bins"] == 5 and ax["blend"]["bins"] == 2 and ax["hemoglobin"]["bins"] == 4
    assert ax["hemoglobin"]["hi"] == 0.5 and ax["hemoglobin"]["spacing"] == "sqrt"
    s = d["settings"]
    assert s["paths"] == 3000 and s["seed"] == 3 and s["distribution"] == "ggx"
    assert abs(s["thickness_mm"] - 0.08) < 1e-12 and abs(s["oxygenation"] - 0.6) < 1e-12
    assert abs(s["roughness"] - 0.3) < 1e-12 and s["seconds"] >= 0
    for c in range(3):
        assert 0 < d["rd_min"][c] < d["rd_max"][c] < 1
        assert 0 < d["stderr_mean"][c] <= d["stderr_max"][c] < 0.05
    # red reflects most, blue least (at the brightest entry)
    assert d["rd_max"][0] > d["rd_max"][1] > d["rd_max"][2]
assert build["paths_per_second"] > 0
for k in ("rd_min", "rd_max", "stderr_max", "settings", "axes", "version"):
    assert build[k] == info[k] == info2[k], k
PY
fi
# Same seed: the same file, whatever the thread count.
"$BIN" lut build -o "$TMP/one.lut" --melanin-bins 3 --blend-bins 2 --hemoglobin-bins 3 --paths 2000 --threads 1 >/dev/null 2>&1
"$BIN" lut build -o "$TMP/two.lut" --melanin-bins 3 --blend-bins 2 --hemoglobin-bins 3 --paths 2000 --threads 2 >/dev/null 2>&1
# Bytes 152..159 hold the build time and 204..207 the header checksum over it.
part() { tail -c +$(($2 + 1)) "$1" | head -c "$3"; }
same=1
for range in "0 152" "160 44" "208 10000"; do
  set -- $range
  cmp -s <(part "$TMP/one.lut" "$1" "$2") <(part "$TMP/two.lut" "$1" "$2") || same=0
done
[ "$same" -eq 1 ] && [ -s "$TMP/one.lut" ] && ok || bad "tables differ between --threads 1 and 2"
"$BIN" help lut >"$TMP/help.txt" 2>&1 && grep -q -- '--melanin-bins' "$TMP/help.txt" && grep -q 'File format' "$TMP/help.txt" && ok || bad "help lut"
"$BIN" help | grep -q '^  lut ' && ok || bad "help does not list lut"

# ------------------------------------------------------------ bad input
# (each parameter's range check is unit-tested in test_lut.c; here one per kind)
OUT="$TMP/out/t.lut"
expect_error lut
expect_error lut frobnicate
expect_error lut build "${SMALL[@]}"
expect_error lut build -o "$OUT" --melanin-bins 1
expect_error lut build -o "$OUT" --melanin-bins 4096 --blend-bins 4096 --hemoglobin-bins 4096
expect_error lut build -o "$OUT" --melanin-bins x
expect_error lut build -o "$OUT" --melanin-range 0.5
expect_error lut build -o "$OUT" --melanin-range 0.8,0.2
expect_error lut build -o "$OUT" --blend-range 0,1.5
expect_error lut build -o "$OUT" --hemoglobin-range nan,1
expect_error lut build -o "$OUT" --spacing log
expect_error lut build -o "$OUT" --distribution phong
expect_error lut build -o "$OUT" --ior 0.5
expect_error lut build -o "$OUT" --paths 0
expect_error lut build -o "$OUT" --frobnicate 3
expect_error lut build -o "$TMP/out/missing-dir/t.lut" "${SMALL[@]}"
expect_error lut info
expect_error lut info "$TMP/none.lut"
expect_error lut info "$TMP/small.lut" "$TMP/small.lut"
head -c 500 "$TMP/small.lut" >"$TMP/truncated.lut"
expect_error lut info "$TMP/truncated.lut"
expect_error info "$TMP/truncated.lut"
grep -q 'truncated.lut' "$TMP/stderr" && ok || bad "error does not name the file: $(cat "$TMP/stderr")"
cp "$TMP/small.lut" "$TMP/flipped.lut"
printf '\x7f' | dd of="$TMP/flipped.lut" bs=1 seek=600 conv=notrunc 2>/dev/null
expect_error lut info "$TMP/flipped.lut"
grep -q 'checksum' "$TMP/stderr" && ok || bad "payload damage not reported as a checksum error: $(cat "$TMP/stderr")"
printf 'not a table' >"$TMP/text.lut"
expect_error lut info "$TMP/text.lut"

skin_summary
