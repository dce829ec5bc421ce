#!/usr/bin/env bash
# Faults (issue 8 item 4): SIGINT during a render saves a valid partial EXR with its spp;
# SIGKILL during a writer never leaves a file at the output path (only an obviously
# temporary one, swept by a later run once stale); a full disk (a file-size limit, and a
# small tmpfs where this machine lets us mount one) is a clear error with no output; a
# render whose film would not fit --max-memory-gb is refused before anything loads.
# Usage: test_faults.sh path/to/skinvdb   (SKIN_SOURCE_DIR: the checkout)
set -u
BIN="$1"
SRC="${SKIN_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}"
. "$(dirname "$0")/lib.sh"
skin_test_init faults
if ! skin_require python3; then skin_summary; exit $?; fi
MOUNTED=""
cleanup() {
  [ -n "$MOUNTED" ] && umount "$MOUNTED" 2>/dev/null
  rm -rf "$TMP"
}
trap cleanup EXIT

# A scene that renders for as long as we let it: the sphere at many spp.
sed -e 's/"resolution": \[128, 128\]/"resolution": [48, 48]/' -e 's/"spp": 16/"spp": 100000/' \
  "$SRC/scenes/sphere.json" >"$TMP/long.json"

# ------------------------------------------------------------ SIGINT: a valid partial render
"$BIN" render "$TMP/long.json" -o "$TMP/partial.exr" --threads 2 >/dev/null 2>"$TMP/int.err" &
pid=$!
# wait until it has rendered a few passes (progress lines go to stderr), at most ~20 s
for _ in $(seq 1 200); do
  sleep 0.1
  [ "$(wc -c <"$TMP/int.err")" -gt 0 ] && break
done
sleep 1
kill -INT "$pid"
wait "$pid"
rc=$?
[ "$rc" -eq 1 ] && ok || bad "SIGINT: exit $rc, expected 1 (interrupted): $(tail -c 300 "$TMP/int.err")"
if [ -f "$TMP/partial.exr" ] && "$BIN" info "$TMP/partial.exr" --json >"$TMP/partial.json" 2>"$TMP/info.err"; then
  ok
  python3 - "$TMP/partial.json" <<'PY' && ok || bad "SIGINT: the partial EXR does not record a positive spp below the requested 100000"
import json, sys
d = json.load(open(sys.argv[1]))
attrs = d.get("attributes", d)
spp = int(attrs.get("spp", attrs.get("skinvdb:spp", 0)))
assert 0 < spp < 100000, spp
PY
else
  bad "SIGINT: no readable partial EXR ($(cat "$TMP/info.err" 2>/dev/null))"
fi
grep -q "interrupted" "$TMP/int.err" && ok || bad "SIGINT: stderr does not say the render was interrupted"

# ------------------------------------------------------------ SIGKILL: nothing at the output path
# envmap writes a large EXR (compute, then write); kill it at a spread of moments.
mkdir -p "$TMP/kill"
for delay in 0.05 0.2 0.4 0.7 1.0 1.5; do
  rm -f "$TMP/kill/sky.exr"
  "$BIN" envmap -o "$TMP/kill/sky.exr" --width 4096 >/dev/null 2>&1 &
  pid=$!
  sleep "$delay"
  kill -KILL "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  if [ -e "$TMP/kill/sky.exr" ]; then
    # it finished before the kill: then it must be whole
    "$BIN" info "$TMP/kill/sky.exr" >/dev/null 2>&1 && ok || bad "SIGKILL at ${delay}s: a broken file at the output path"
  else
    ok
  fi
  for f in "$TMP"/kill/* "$TMP"/kill/.??*; do
    [ -e "$f" ] || continue
    case "$(basename "$f")" in
      sky.exr | .sky.skinvdb-tmp-*.exr) ;;
      *) bad "SIGKILL at ${delay}s: unexpected file $(basename "$f")" ;;
    esac
  done
done
# A stale temporary (older than an hour) is swept by the next writer in that folder.
: >"$TMP/kill/.old.skinvdb-tmp-AbCdEf.exr"
touch -d '2 hours ago' "$TMP/kill/.old.skinvdb-tmp-AbCdEf.exr"
"$BIN" envmap -o "$TMP/kill/small.exr" --width 64 >/dev/null 2>&1 || bad "envmap into the kill folder failed"
[ ! -e "$TMP/kill/.old.skinvdb-tmp-AbCdEf.exr" ] && ok || bad "a stale temporary was not swept"

# ------------------------------------------------------------ disk full
# expect_io_error DIR ARGS...: exit 1, one error line, nothing left in DIR.
expect_io_error() {
  local dir="$1"; shift
  local what="$1"; shift
  "$@" >/dev/null 2>"$TMP/full.err"
  local rc=$?
  [ "$rc" -eq 1 ] || { bad "$what: exit $rc, expected 1: $(head -c 300 "$TMP/full.err")"; return; }
  [ "$(grep -c '^skinvdb: error: ' "$TMP/full.err")" -eq 1 ] || { bad "$what: not one error line: $(cat "$TMP/full.err")"; return; }
  [ -z "$(ls -A "$dir")" ] || { bad "$what: left $(ls -A "$dir")"; rm -rf "${dir:?}"/* "$dir"/.??*; return; }
  ok
}
mkdir -p "$TMP/full"
# A file-size limit makes write() fail with EFBIG once the file passes 256 KiB (SIGXFSZ
# ignored, as a full disk gives ENOSPC without a signal).
expect_io_error "$TMP/full" "file-size limit: envmap" \
  bash -c "trap '' XFSZ; ulimit -f 256; exec '$BIN' envmap -o '$TMP/full/sky.exr' --width 2048"
expect_io_error "$TMP/full" "file-size limit: render" \
  bash -c "trap '' XFSZ; ulimit -f 16; exec '$BIN' render '$SRC/scenes/sphere.json' --spp 1 -o '$TMP/full/r.exr'"
# A real full file system where we may mount one (root, not in a restricted container).
mkdir -p "$TMP/tmpfs"
if [ "$(id -u)" -eq 0 ] && mount -t tmpfs -o size=512k tmpfs "$TMP/tmpfs" 2>/dev/null; then
  MOUNTED="$TMP/tmpfs"
  expect_io_error "$TMP/tmpfs" "full tmpfs: envmap" "$BIN" envmap -o "$TMP/tmpfs/sky.exr" --width 2048
  umount "$TMP/tmpfs" && MOUNTED=""
else
  echo "note: cannot mount a tmpfs here: the full-disk case runs with the file-size limit only" >&2
fi

# ------------------------------------------------------------ memory budget
sed -e 's/"resolution": \[128, 128\]/"resolution": [8192, 8192]/' "$SRC/scenes/sphere.json" >"$TMP/big.json"
"$BIN" render "$TMP/big.json" -o "$TMP/big.exr" --max-memory-gb 1 >/dev/null 2>"$TMP/mem.err"
rc=$?
if [ "$rc" -eq 2 ] && [ "$(wc -l <"$TMP/mem.err")" -eq 1 ] && grep -q 'max-memory-gb' "$TMP/mem.err" && [ ! -e "$TMP/big.exr" ]; then
  ok
else
  bad "memory budget: exit $rc: $(cat "$TMP/mem.err")"
fi
# ... while a crop of the same frame fits.
"$BIN" render "$TMP/big.json" -o "$TMP/crop.exr" --max-memory-gb 1 --crop 4000,4000,4008,4008 --spp 1 >/dev/null 2>&1 &&
  ok || bad "memory budget: a small crop of a big frame was refused"

skin_summary
