"""Cost exponents and their parts from a growth CSV (bench/growth/run.sh; BENCHMARKS.md §2.4).

For each (code, v_eff, angles, tolerance) with at least two sizes in [10, 50] µm: the least-squares
slope of ln CPU-s against ln r_eff, and for glory the slopes of its parts, which add up to the
counted work's: radii, terms per radius, angle evaluations per term. Usage: python3 fit.py CSV
"""

import csv
import math
import sys


def slope(pts):
    if len(pts) < 2:
        return float("nan")
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx else float("nan")


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    keys = sorted({(r["code"], r["v_eff"], r["angles"], r["tolerance"]) for r in rows})
    print("code v_eff angles tol | sizes | CPU | radii  terms/radius  evals/term | work")
    for k in keys:
        sel = [r for r in rows if (r["code"], r["v_eff"], r["angles"], r["tolerance"]) == k]
        sel = [r for r in sel if 10 <= float(r["r_eff_um"]) <= 50 and float(r["cpu_s"]) > 0]
        if len(sel) < 2:
            continue
        lr = lambda f: [(math.log(float(r["r_eff_um"])), math.log(f(r))) for r in sel]
        cpu = slope(lr(lambda r: float(r["cpu_s"])))
        line = f"{' '.join(k)} | {','.join(r['r_eff_um'] for r in sel)} | {cpu:.2f}"
        if k[0].startswith("glory"):
            radii = slope(lr(lambda r: float(r["radii"])))
            tpr = slope(lr(lambda r: float(r["terms"]) / float(r["radii"])))
            ept = slope(lr(lambda r: float(r["work"]) / float(r["terms"])))
            work = slope(lr(lambda r: float(r["work"])))
            line += f" | {radii:.2f}  {tpr:.2f}  {ept:.2f} | {work:.2f}"
        print(line)


if __name__ == "__main__":
    main()
