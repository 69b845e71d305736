#!/usr/bin/env bash
# Regenerates every picture in docs/img/ with the commands docs/gallery.md shows beside them.
#
#   scripts/gallery.sh          # builds glory (release) and renders the gallery
#
# Tables come from the local cache (~/.cache/glory/tables) or are computed here. The Mitsuba
# comparison picture (docs/img/mitsuba-delta-e.png) is made by bench/mitsuba/run.sh, which needs
# the Python packages of scripts/requirements-test.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p glory-cli --bin glory
bin="${CARGO_TARGET_DIR:-target}/release/glory"
out=docs/img
"$bin" render --preset fog -o "$out/fog.png"
for p in fog-dense fog-medium fog-thin emei-3pm emei-4pm emei-5pm aircraft; do
  "$bin" render --preset "$p" --width 480 --height 360 -o "$out/$p.png"
done
"$bin" plot fig5 -o "$out/fig5.svg"
