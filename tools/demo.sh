#!/usr/bin/env bash
# The main job on the bundled head, as far as skinvdb implements it today.
# Installs what is missing, builds (Release), and writes everything under out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
bash tools/build.sh release
BIN=build/skinvdb
mkdir -p out

echo "== bio: optical coefficients of a fair skin (Cm 0.02, blend 0.5, Ch 0.025)"
$BIN bio --melanin 0.02 --blend 0.5 --hemoglobin 0.025
$BIN bio --melanin 0.02 --blend 0.5 --hemoglobin 0.025 --json > out/bio.json

echo "== done: outputs in out/"
ls -l out
