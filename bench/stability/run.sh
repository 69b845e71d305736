#!/usr/bin/env bash
# The stability map from the stored oracle, in one command (from the repository root):
#
#   bench/stability/run.sh            # the peers' answers, scatrs', then both maps into docs/
#
# The oracle's values (bench/stability/oracle.csv) are NOT recomputed here: they change only with
# the grid, by `nice -n 10 ~/.cache/glory/venv/bin/python bench/stability/generate.py`.
# PYTHON (default ~/.cache/glory/venv/bin/python) needs the packages of scripts/requirements-test.txt.
set -euo pipefail
cd "$(dirname "$0")/../.."
py=${PYTHON:-$HOME/.cache/glory/venv/bin/python}
nice -n 10 "$py" bench/stability/peers.py --timeout "${PEER_TIMEOUT:-20}"
nice -n 10 cargo run --release -p glory-optics --example stability_scatrs
nice -n 10 cargo run --release -p glory-cli -- chart stability -o docs/stability.png
