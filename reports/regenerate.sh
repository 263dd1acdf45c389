#!/usr/bin/env bash
# Regenerates reports/corpus/ from corpus/meshes: every number and picture in it comes from this run.
# Needs opj_compress/opj_decompress and draco_encoder/draco_decoder on PATH for the anchors (Debian packages
# libopenjp2-tools and draco); installs nothing itself, and without them the report is gimcodec's alone.
set -euo pipefail
cd "$(dirname "$0")/.."
C=corpus/meshes
cargo run --release -- rd "$C/spot.obj" "$C/fertility.obj" "$C/rocker-arm.obj" "$C/stanford-bunny.obj" "$C/horse.ply" "$C/igea.obj" \
  --out reports/corpus --sizes 257,513 --params auto,floater --coder context,plain --bpv 0.25,0.5,1,2,4,8,16,32,64 --jobs 2 --samples 100000 --anchors > /dev/null
