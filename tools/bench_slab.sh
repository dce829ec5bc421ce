#!/usr/bin/env bash
# Slab throughput: photons/s and collisions/s per core for the skin slab
# (Cm, blend, Ch) = (0.02, 0.5, 0.025), t = 0.1 mm, semi-infinite dermis, ior 1.4,
# roughness 0.35, one thread; each channel alone (per-channel estimator) and all three
# at once (spectral tracking). Anchor: MCML runs about 0.1 M photons/s on one core of
# this machine for the red channel of this slab.
#   tools/bench_slab.sh [paths]     (default 400000)
set -euo pipefail
cd "$(dirname "$0")/.."
paths="${1:-400000}"
[ -x build/skinvdb ] || bash tools/build.sh release >/dev/null
BIN=${SKIN_BIN:-build/skinvdb}
slab=(slab --melanin 0.02 --blend 0.5 --hemoglobin 0.025 --threads 1 --paths "$paths" --json)
printf '%-22s %14s %16s %12s %10s\n' "run (1 thread)" "photons/s" "collisions/s" "Rd" "vs MCML"
for ch in r g b; do
  $BIN "${slab[@]}" --estimator per-channel --channels "$ch" 2>/dev/null >"/tmp/bench_slab_$ch.json"
  python3 - "$ch" "/tmp/bench_slab_$ch.json" <<'PY'
import json, sys
ch, path = sys.argv[1], sys.argv[2]
d = json.load(open(path))
i = "rgb".index(ch)
pps = d["paths"] / d["seconds"]
print(f"{'per-channel ' + ch:<22} {pps:14.3e} {d['events_per_second']:16.3e} {d['rd'][i]:12.5f} {pps / 1e5:9.1f}x")
PY
done
$BIN "${slab[@]}" --estimator spectral 2>/dev/null >/tmp/bench_slab_spectral.json
python3 - /tmp/bench_slab_spectral.json <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
pps = d["paths"] / d["seconds"]
null = d["null_events"] / max(1, d["null_events"] + d["scattering_events"])
print(f"{'spectral (r,g,b)':<22} {pps:14.3e} {d['events_per_second']:16.3e} {d['rd'][0]:12.5f} {pps / 1e5:9.1f}x"
      f"   (null collisions {100 * null:.0f} %)")
PY
