#!/usr/bin/env bash
# How the table builder's cost grows with droplet size (BENCHMARKS.md, "How the builder's cost
# grows"): gamma droplets r_eff 2–50 µm, v_eff 0.02 and 0.1, m = 1.333 at 550 nm, the glory slice
# (601 angles 150–180°) and the full sphere (1801 angles 0–180°), tolerances 1e-2 and 1e-3; the
# builder without its size bands (as before them) and scatrs 0.3.0 (rtol 1e-4 and 1e-5, one
# thread) where they finish in reasonable time, all in one run. Writes docs/builder-growth.csv
# (copied to bench/results/ with the date) and draws docs/builder-growth.png (`glory chart growth`).
#
# Run from the repository root: bench/growth/run.sh   (about 30 CPU-minutes; nice'd)
# `bench/growth/run.sh goals` runs only the rows the goals read (about 4 CPU-minutes): the slice at
# 1e-3 for r_eff 10, 20, 25, 50 µm, the full sphere at 10 µm, scatrs rtol 1e-5 at 10 µm, and the
# radius rules (`glory-k7`, `glory-k21`: the 7- and 21-point Gauss–Kronrod pairs) beside the
# default at 10 µm with their true error against a build at 1e-5, and the 7-point pair at 25 µm.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p glory-optics --example builder_growth
cargo build --release -p glory-cli
bin="${CARGO_TARGET_DIR:-target}/release"
stamp=$(date -u +%Y-%m-%dT%H%M)
if [ "${1:-}" = goals ]; then
  {
    GLORY_GROWTH_REF=1e-5 nice -n 10 "$bin/examples/builder_growth" \
      glory 10 0.1 slice 1e-3 glory-k7 10 0.1 slice 1e-3 glory-k21 10 0.1 slice 1e-3
    nice -n 10 "$bin/examples/builder_growth" \
      glory 10 0.1 sphere 1e-3 glory 20 0.1 slice 1e-3 glory 25 0.1 slice 1e-3 \
      glory-k7 25 0.1 slice 1e-3 glory 50 0.1 slice 1e-3 scatrs 10 0.1 slice 1e-5 | tail -n +2
  } | tee docs/builder-growth.csv
  cp docs/builder-growth.csv "bench/results/builder-growth-goals-$stamp.csv"
  "$bin/glory" chart growth -o docs/builder-growth.png
  exit 0
fi
args=()
for r in 2 5 10 20 25 35 50; do
  for v in 0.1 0.02; do
    for set in slice sphere; do
      for tol in 1e-3 1e-2; do
        # r_eff 25 only for the goal's case.
        if [ "$r" = 25 ] && { [ "$v" != 0.1 ] || [ "$tol" != 1e-3 ]; }; then continue; fi
        args+=(glory "$r" "$v" "$set" "$tol")
      done
    done
  done
  # The builder as before the size bands, beside it.
  args+=(glory-1band "$r" 0.1 slice 1e-3)
  if [ "$r" -le 25 ]; then args+=(glory-1band "$r" 0.1 sphere 1e-3); fi
  # scatrs where it finishes in minutes: rtol 1e-5 reaches about glory's 1e-3 (BENCHMARKS.md §2).
  if [ "$r" -le 10 ]; then args+=(scatrs "$r" 0.1 slice 1e-5); fi
  if [ "$r" -le 20 ]; then args+=(scatrs "$r" 0.1 slice 1e-4); fi
  if [ "$r" -le 5 ]; then args+=(scatrs "$r" 0.1 sphere 1e-5); fi
done
nice -n 10 "$bin/examples/builder_growth" "${args[@]}" | tee docs/builder-growth.csv
cp docs/builder-growth.csv "bench/results/builder-growth-$stamp.csv"
"$bin/glory" chart growth -o docs/builder-growth.png
