"""glory.mie against miepython on the same arrays, in one process, one after the other.

    python bench/python/mie_vs_miepython.py [--repeats 5] > bench/results/python-mie-<date>.txt

Each case is a set of spheres (x array, one m) and angles; both codes compute Qext, Qsca, Qback, g
and S1, S2 at every angle for every sphere. miepython 3 takes an array of x in efficiencies_mx
(its numba loop) and one x per call in S1_S2 (norm='wiscombe', Bohren & Huffman's amplitudes up to
the sign convention of m); glory.mie takes the whole array at once. Both are warmed up first
(numba compiles on its first call). Each code's best of --repeats: wall time and CPU time of the
process (all threads: glory shares the spheres among the cores, miepython runs on one). The
largest disagreement is printed beside each row (miepython stops at Wiscombe's term count, so it
is not zero; below x = 0.1 miepython switches to its small-sphere approximation).
"""

import argparse
import os
import platform
import time

# miepython >= 3 is pure Python unless this is set before it is imported: its numba kernels are
# its fast path, and the one measured. One numba thread (it does not thread these loops anyway).
os.environ.setdefault("MIEPYTHON_USE_JIT", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import miepython  # noqa: E402
import numpy as np  # noqa: E402

import glory  # noqa: E402


def run_miepython(x, m, mu):
    qext, qsca, qback, g = miepython.efficiencies_mx(np.conj(m), x)
    s1 = np.empty((len(x), len(mu)), complex)
    s2 = np.empty_like(s1)
    for i, xi in enumerate(x):
        a, b = miepython.S1_S2(np.conj(m), xi, mu, norm="wiscombe")
        s1[i], s2[i] = np.conj(a), np.conj(b)
    return qext, qsca, qback, g, s1, s2


def run_glory(x, m, angles):
    r = glory.mie(x, m, angles)
    return r.qext, r.qsca, r.qback, r.g, r.s1, r.s2


def best(f, repeats):
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        out = f()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return min(walls), min(cpus), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    cases = [
        ("fog droplets at one wavelength", np.linspace(1.0, 300.0, 1000), 1.333 + 1e-8j,
         np.linspace(0.0, 180.0, 181)),
        ("small absorbing spheres", np.linspace(0.05, 5.0, 10000), 1.5 + 0.1j,
         np.linspace(0.0, 180.0, 181)),
        ("large drops, the glory's angles", np.linspace(500.0, 2000.0, 100), 1.333 + 1e-8j,
         np.linspace(170.0, 180.0, 201)),
    ]
    print(f"date (UTC): {time.strftime('%Y-%m-%dT%H:%M:%S', time.gmtime())}")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()}")
    print(f"python {platform.python_version()}, numpy {np.__version__}, "
          f"miepython {miepython.__version__} (numba JIT: {miepython.USE_JIT}), "
          f"glory {glory.__version__} ({glory.ENGINE_VERSION})")
    print(f"best of {args.repeats}; CPU = the process's user+sys over all its threads\n")
    header = (f"{'case':34} {'spheres':>7} {'angles':>6} {'glory wall':>11} {'glory CPU':>10} "
              f"{'miepy wall':>11} {'miepy CPU':>10} {'wall ratio':>10} {'CPU ratio':>9} "
              f"{'max |ΔS|/max|S|':>15} {'max ΔQext/Qext':>14}")
    print(header)
    for name, x, m, angles in cases:
        mu = np.cos(np.radians(angles))
        run_glory(x[:10], m, angles)
        run_miepython(x[:10], m, mu)
        gw, gc, g = best(lambda: run_glory(x, m, angles), args.repeats)
        mw, mc, p = best(lambda: run_miepython(x, m, mu), args.repeats)
        ds = max(np.max(np.abs(g[k] - p[k]) / np.max(np.abs(p[k]), axis=1, keepdims=True))
                 for k in (4, 5))
        dq = np.max(np.abs(g[0] - p[0]) / p[0])
        print(f"{name:34} {len(x):7d} {len(angles):6d} {gw * 1e3:9.1f}ms {gc * 1e3:8.1f}ms "
              f"{mw * 1e3:9.1f}ms {mc * 1e3:8.1f}ms {mw / gw:9.1f}x {mc / gc:8.1f}x "
              f"{ds:15.1e} {dq:14.1e}")
    print(f"\nload average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
