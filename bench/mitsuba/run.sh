#!/usr/bin/env bash
# glory against Mitsuba 3 on the `fog` preset at 550 nm, shadow included (see compare.py).
#
#   bench/mitsuba/run.sh [WIDTH HEIGHT SPP SEEDS]     # default 96 72 1024 4
#
# Needs the Python of scripts/requirements-test.txt (mitsuba, drjit, numpy) as $GLORY_PYTHON or the
# test venv, and for Mitsuba's LLVM variant a libLLVM it supports (DRJIT_LIBLLVM_PATH; LLVM 19 works,
# Debian's default 14 does not); GLORY_MITSUBA_VARIANT=scalar_rgb runs without it, slower.
set -euo pipefail
cd "$(dirname "$0")/../.."
w=${1:-96}; h=${2:-72}; spp=${3:-1024}; seeds=${4:-4}
py="${GLORY_PYTHON:-${GLORY_VENV:-$HOME/.cache/glory/venv}/bin/python}"
out=bench/results/mitsuba-$(date -u +%Y-%m-%dT%H%M)
mkdir -p "$out"
cargo run --release -q -p glory-render --example mitsuba_input -- "$w" "$h" > "$out/input.json"
"$py" - "$out/input.json" "$spp" "$seeds" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["spp"] = int(sys.argv[2]); d["seeds"] = int(sys.argv[3])
json.dump(d, open(sys.argv[1], "w"))
PY
/usr/bin/time -f "mitsuba: %e s wall, %U s user" "$py" render/tests/it/mitsuba_fog.py "$out/input.json" > "$out/mitsuba.json"
"$py" bench/mitsuba/compare.py "$out/input.json" "$out/mitsuba.json" docs/img/mitsuba-550nm.png | tee "$out/compare.txt"
