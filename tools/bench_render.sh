#!/usr/bin/env bash
# Render throughput on the skin sphere and the bundled head (homogeneous mode, 2 threads):
# samples/s, samples per CPU-second, collisions/s, null-collision share, peak RSS.
# Anchor: Blender Cycles 3.4 (Debian) renders a random-walk SSS skin sphere, 512², at
# about 0.35 M samples per CPU-second on this machine.
#   tools/bench_render.sh [spp]   (default 64)
set -euo pipefail
cd "$(dirname "$0")/.."
spp="${1:-64}"
BIN=${SKIN_BIN:-build/skinvdb}
[ -x "$BIN" ] || bash tools/build.sh release >/dev/null
mkdir -p out/bench
printf '%-24s %8s %12s %14s %14s %8s %10s\n' scene spp samples/s "samples/CPU-s" collisions/s null% "RSS MiB"
for scene in sphere head_homogeneous; do
  json="out/bench/$scene.json"
  /usr/bin/time -f '%U %S' -o "out/bench/$scene.cpu" \
    "$BIN" render "scenes/$scene.json" -o "out/bench/$scene.exr" --no-png --spp "$spp" --threads 2 --json \
    >"$json" 2>/dev/null
  python3 - "$scene" "$json" "out/bench/$scene.cpu" <<'PY'
import json, sys
name, path, cpu_path = sys.argv[1:4]
d = json.load(open(path))
user, system = (float(x) for x in open(cpu_path).read().split())
cpu = user + system
real, null = d["real_collisions"], d["null_collisions"]
print(f"{name:<24} {d['spp']:8d} {d['samples_per_second']:12.3e} {d['samples'] / cpu:14.3e} "
      f"{d['collisions_per_second']:14.3e} {100.0 * null / max(1, real + null):7.1f}% {d['peak_rss_mib']:10.0f}")
PY
done
echo "(samples/CPU-s against Cycles' ~3.5e5 on a 512² SSS sphere; resolution as in each scene file)"
