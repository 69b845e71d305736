#!/usr/bin/env bash
# glory against Mitsuba 3 in colour on the `fog` preset, shadow included: Mitsuba's volumetric path
# tracer (render/tests/it/mitsuba_scene.py) renders each wavelength band from glory's own Mitsuba
# export (a tabphase per band), both pictures go through glory's colour pipeline, and the
# CIEDE2000 map goes to docs/img/mitsuba-delta-e.png (render/examples/mitsuba_input.rs).
#
#   bench/mitsuba/run.sh [WIDTH HEIGHT FOV_DEG WAVELENGTHS SPP SEEDS]   # default 64 48 24 420:700:8 1024 4
#
# Needs the Python of scripts/requirements-test.txt (mitsuba, drjit, numpy) as $GLORY_PYTHON or the
# test venv; Mitsuba's LLVM variant needs a libLLVM it supports (DRJIT_LIBLLVM_PATH; Debian's
# libllvm19 works, its default 14 does not), else it runs scalar_rgb.
set -euo pipefail
cd "$(dirname "$0")/../.."
w=${1:-64}; h=${2:-48}; fov=${3:-24}; wl=${4:-420:700:8}; spp=${5:-1024}; seeds=${6:-4}
py="${GLORY_PYTHON:-${GLORY_VENV:-$HOME/.cache/glory/venv}/bin/python}"
[ -n "${DRJIT_LIBLLVM_PATH:-}" ] || [ ! -f /usr/lib/x86_64-linux-gnu/libLLVM-19.so ] ||
  export DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so
out=bench/results/mitsuba-$(date -u +%Y-%m-%dT%H%M)
mkdir -p "$out"
ex() { cargo run --release -q -p glory-render --example mitsuba_input -- "$@"; }
ex input "$out" "$w" "$h" "$fov" "$wl" 2> "$out/export.txt"
"$py" - "$out/input.json" "$spp" "$seeds" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["spp"] = int(sys.argv[2]); d["seeds"] = int(sys.argv[3])
json.dump(d, open(sys.argv[1], "w"))
PY
/usr/bin/time -f "mitsuba: %e s wall, %U s user, %S s sys" -o "$out/time.txt" \
  "$py" render/tests/it/mitsuba_scene.py "$out/input.json" > "$out/mitsuba.json"
ex compose "$out" docs/img/mitsuba-delta-e.png | tee "$out/compare.txt"
cat "$out/time.txt"
# The raw pictures are large; keep the table, the timing and the export's report.
rm -f "$out/mitsuba.json" "$out/glory.json" "$out/media.py"
