#!/usr/bin/env bash
# Spherical geometry images against the disk cut (issue 10): the closed genus-0 corpus meshes converted both ways at
# 257², then coded at the same byte budgets; reports/spherical/report.md gives lossless PSNR, stretch, folded quads
# and the bytes each needs to reach 60–75 dB. The bunny is not here: it has boundaries, and `--param spherical`
# refuses it (see the last line of the run's output).
set -euo pipefail
cd "$(dirname "$0")/.."
C=corpus/meshes
cargo run --release -- rd "$C/spot.obj" "$C/horse.ply" "$C/igea.obj" \
  --out reports/spherical --sizes 257 --params stretch,spherical --coder context \
  --bytes 400,700,1000,1500,2000,3000,4000,6000,8000,12000,16000,32000 --jobs 2 --samples 100000 > /dev/null
cargo run --release -- convert "$C/stanford-bunny.obj" -o /tmp/spherical-bunny.gim --param spherical 2>&1 | tail -1 || true
