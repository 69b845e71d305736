#!/usr/bin/env python3
"""Write the oracle's values over the stability map's grid to bench/stability/oracle.csv.

    nice -n 10 ~/.cache/glory/venv/bin/python bench/stability/generate.py [--workers 2]

Run it again only when the grid below changes (about 12 CPU-minutes with gmpy2 installed,
most of it in the three cells at x = 1e5). Every
cell is computed at DIGITS significant digits; the cells of CHECKED are computed again at
CHECK_DIGITS, and the `agree_digits` column holds −log10 of the largest difference between the
two (relative for the efficiencies, relative to max |S| for S1 and S2), capped at 60.
"""

import argparse
import math
import multiprocessing as mp_
import os
import sys
import time

import mpmath

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import oracle  # noqa: E402

DIGITS = 40
CHECK_DIGITS = 60
# x: three points per decade from 1e-6 to 1e4 at every m; x = 1e5 (30–50 CPU-seconds a cell)
# at the m of M_LARGE_X only.
XS = [float(f"{10 ** (k / 3):.6g}") for k in range(-18, 13)]
M_RE = [0.5, 1.0001, 1.01, 1.33, 2.0, 5.0, 10.0]
M_IM = [0.0, 1e-3, 0.1, 1.0, 10.0]
X_LARGE = 1e5
M_LARGE_X = [(1.0001, 0.0), (1.33, 0.0), (10.0, 10.0)]
ANGLES = [0.0, 30.0, 90.0, 150.0, 179.0, 180.0]
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "oracle.csv")


def checked(x, re, im):
    """Cells computed at two precisions: every cell up to x = 1e3, and a few at x = 1e4."""
    if x <= 1e3:
        return True
    if x <= 1e4:
        return (re, im) in {(1.33, 0.0), (0.5, 0.0), (1.0001, 0.0), (10.0, 10.0), (2.0, 1.0)}
    return False


def values(r):
    v = [r["qext"], r["qsca"], r["qback"], r["g"]]
    for s1, s2 in zip(r["s1"], r["s2"]):
        v += [s1.real, s1.imag, s2.real, s2.imag]
    return v


def agreement(r, q):
    """−log10 of the largest difference between two evaluations of one cell."""
    worst = mpmath.mpf(0)
    for k in ("qext", "qsca", "qback", "g"):
        if q[k] != 0:
            worst = max(worst, abs(r[k] - q[k]) / abs(q[k]))
    for key in ("s1", "s2"):
        scale = max(abs(s) for s in q[key])
        for a, b in zip(r[key], q[key]):
            worst = max(worst, abs(a - b) / scale)
    return 60.0 if worst == 0 else min(60.0, -float(mpmath.log10(worst)))


def cell(args):
    x, re, im = args
    t0 = time.process_time()
    m = complex(re, im)
    r = oracle.sphere(x, m, ANGLES, DIGITS)
    agree = ""
    if checked(x, re, im):
        agree = f"{agreement(r, oracle.sphere(x, m, ANGLES, CHECK_DIGITS)):.1f}"
    row = [repr(x), repr(re), repr(im), str(r["terms"]), agree]
    row += [mpmath.nstr(v, 17, min_fixed=1, max_fixed=0) for v in values(r)]
    return (x, re, im), ",".join(row), time.process_time() - t0


def header():
    cols = ["x", "m_re", "m_im", "terms", "agree_digits", "qext", "qsca", "qback", "g"]
    for a in ANGLES:
        t = f"{a:g}"
        cols += [f"s1re_{t}", f"s1im_{t}", f"s2re_{t}", f"s2im_{t}"]
    return ",".join(cols)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=OUT)
    ap.add_argument("--resume", action="store_true",
                    help="keep the rows of an interrupted run (OUT.partial) and compute the rest")
    args = ap.parse_args()
    cells = [(x, re, im) for x in XS for re in M_RE for im in M_IM]
    cells += [(X_LARGE, re, im) for re, im in M_LARGE_X]
    # Cheap cells first, so that a partial run still covers the small and moderate x.
    cells.sort(key=lambda c: (c[0] * (1 + abs(complex(c[1], c[2]))), c))
    rows = {}
    partial = args.out + ".partial"
    if args.resume and os.path.exists(partial):
        with open(partial) as f:
            for line in f:
                v = line.split(",")
                if len(v) > 5:
                    rows[(float(v[0]), float(v[1]), float(v[2]))] = line.rstrip("\n")
        cells = [c for c in cells if c not in rows]
    with mp_.Pool(args.workers) as pool, open(partial, "a" if args.resume else "w") as log:
        for i, (key, row, secs) in enumerate(pool.imap_unordered(cell, cells)):
            rows[key] = row
            log.write(row + "\n")
            log.flush()
            print(f"{i + 1}/{len(cells)} x={key[0]:g} m={key[1]}+{key[2]}i {secs:.1f} s",
                  file=sys.stderr, flush=True)
    with open(args.out, "w") as f:
        f.write(f"# Lorenz-Mie oracle (bench/stability/oracle.py, mpmath {mpmath.__version__}, "
                f"{DIGITS} digits; agree_digits: against {CHECK_DIGITS} digits).\n")
        f.write("# Made by: nice -n 10 ~/.cache/glory/venv/bin/python bench/stability/generate.py\n")
        f.write("# Convention: m = n + i kappa (kappa >= 0 absorbs); Bohren & Huffman S1, S2 "
                "(Qext = 4 Re S(0)/x^2); Qback = |sum (2n+1)(-1)^n (a_n - b_n)|^2 / x^2; "
                "angles in degrees.\n")
        f.write(header() + "\n")
        for key in sorted(rows, key=lambda k: (k[1], k[2], k[0])):
            f.write(rows[key] + "\n")
    os.unlink(partial)


if __name__ == "__main__":
    main()
