#!/usr/bin/env bash
# The main job on the bundled default scene: render the Cornell box, write EXR + PNG.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-out/cornell-box}
mkdir -p "$OUT"
build/bin/smokevis render scenes/cornell-box/scene.json --method pt --spp "${SPP:-64}" \
  --out "$OUT/cornell-box.exr" --png "$OUT/cornell-box.png" --stats "$OUT/stats.json"
echo "wrote $(pwd)/$OUT/cornell-box.exr, $(pwd)/$OUT/cornell-box.png and $(pwd)/$OUT/stats.json"
