#!/usr/bin/env python3
"""The Python peers (miepython, scattnlay, PyMieScatt) on every cell of the oracle's grid.

    nice -n 10 ~/.cache/glory/venv/bin/python bench/stability/peers.py [--timeout 60]

Writes bench/stability/peers.csv: one row per peer and cell, with the peer's values converted to the
project's convention (m = n + iκ, κ ≥ 0 absorbing; Bohren & Huffman's unnormalised S1, S2) and a
status: `ok` (finite numbers), `nan` (a NaN or infinity among them), `refused` (the call raised an
exception: its message is kept), `crash` (the process died), `timeout` (no answer within --timeout
seconds; once a peer has timed out at some x, its cells at that x and above are not tried and say
`timeout` too). `glory chart stability` turns the values into errors against the oracle.

Each peer is called through its public API, in its documented convention:
* miepython 3.3: m = n − iκ, so it is given conj(m); `efficiencies_mx(conj m, x)` and
  `S1_S2(conj m, x, μ, norm="wiscombe")` (raw amplitudes, the complex conjugates of ours).
* scattnlay 2.4: `scattnlay([x], [m], θ)`, the project's convention already.
* PyMieScatt 1.8.1.1: `MieQ(m, λ = π, d = x)` (its size parameter is πd/λ) and `MieS1S2(m, x, μ)`
  per angle, the project's convention already; scipy ≥ 1.14 lacks `scipy.integrate.trapz`, which it
  imports, so it is aliased to `trapezoid` first.
"""

import argparse
import csv
import json
import math
import os
import select
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
PEERS = ["miepython", "scattnlay", "pymiescatt"]


def worker(peer):
    """Read one cell per line on stdin, answer one JSON line per cell on stdout."""
    os.environ.setdefault("MIEPYTHON_USE_JIT", "1")
    import numpy as np

    out = sys.stdout
    # scattnlay's C++ may print to stdout: keep the protocol on a duplicate of the real stdout.
    proto = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    if peer == "miepython":
        import miepython

        version = miepython.__version__

        def fn(x, m, th):
            mm = np.conj(m)
            qext, qsca, qback, g = miepython.efficiencies_mx(mm, x)
            s1, s2 = miepython.S1_S2(mm, x, np.cos(np.radians(th)), norm="wiscombe")
            return [qext, qsca, qback, g], np.conj(s1), np.conj(s2)
    elif peer == "scattnlay":
        import importlib.metadata

        from scattnlay import scattnlay

        version = importlib.metadata.version("scattnlay")

        def fn(x, m, th):
            r = scattnlay(np.array([x]), np.array([m], dtype=complex), np.radians(th))
            _, qext, qsca, _, qbk, _, g, _, s1, s2 = r
            return [qext, qsca, qbk, g], np.asarray(s1), np.asarray(s2)
    else:
        import importlib.metadata

        import scipy.integrate

        if not hasattr(scipy.integrate, "trapz"):
            scipy.integrate.trapz = scipy.integrate.trapezoid
        import PyMieScatt as ps

        version = importlib.metadata.version("PyMieScatt")

        def fn(x, m, th):
            qext, qsca, _, g, _, qback, _ = ps.MieQ(m, np.pi, x)
            s1, s2 = [], []
            for u in np.cos(np.radians(th)):
                a, b = ps.MieS1S2(m, x, u)
                s1.append(a)
                s2.append(b)
            return [qext, qsca, qback, g], np.array(s1), np.array(s2)

    del out
    proto.write(json.dumps({"version": version}) + "\n")
    proto.flush()
    for line in sys.stdin:
        c = json.loads(line)
        try:
            q, s1, s2 = fn(c["x"], complex(c["m_re"], c["m_im"]), np.array(c["angles"]))
            vals = [float(np.real(v)) for v in q]
            for a, b in zip(s1, s2):
                vals += [float(np.real(a)), float(np.imag(a)), float(np.real(b)), float(np.imag(b))]
            ok = all(math.isfinite(v) for v in vals)
            ans = {"status": "ok" if ok else "nan", "values": [repr(v) for v in vals]}
        except Exception as e:  # the peer refused the input
            ans = {"status": "refused", "message": f"{type(e).__name__}: {e}"[:200]}
        proto.write(json.dumps(ans) + "\n")
        proto.flush()


class Peer:
    def __init__(self, name):
        self.name = name
        self.proc = None
        self.version = None

    def start(self):
        self.proc = subprocess.Popen(
            [sys.executable, os.path.abspath(__file__), "--worker", self.name],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        self.version = json.loads(self.proc.stdout.readline())["version"]

    def stop(self):
        if self.proc:
            self.proc.kill()
            self.proc.wait()
            self.proc = None

    def call(self, cell, timeout):
        if self.proc is None:
            self.start()
        try:
            self.proc.stdin.write(json.dumps(cell) + "\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            self.stop()
            return {"status": "crash", "message": "the process died"}
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        if not ready:
            self.stop()
            return {"status": "timeout", "message": f"no answer in {timeout:g} s"}
        line = self.proc.stdout.readline()
        if not line:
            code = self.proc.wait()
            self.proc = None
            return {"status": "crash", "message": f"the process died (exit {code})"}
        return json.loads(line)


def read_oracle(path):
    with open(path) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    head, body = rows[0], rows[1:]
    angles = [float(h.split("_")[1]) for h in head if h.startswith("s1re_")]
    return angles, [(float(r[0]), float(r[1]), float(r[2])) for r in body]


def run_peer(name, cells, angles, timeout, done, rows, lock):
    """Every cell not in `done` for one peer, appending rows (under `lock`)."""
    p = Peer(name)
    slow_from = math.inf
    for i, (x, re, im) in enumerate(cells):
        if (name, x, re, im) in done:
            continue
        if x >= slow_from:
            ans = {"status": "timeout", "message": f"not run: a call at x = {slow_from:g} "
                   f"took over {timeout:g} s"}
        else:
            if p.proc is None:
                p.start()
            ans = p.call({"x": x, "m_re": re, "m_im": im, "angles": angles}, timeout)
            if ans["status"] == "timeout":
                slow_from = x
        with lock:
            rows.append([name, p.version or "", repr(x), repr(re), repr(im), ans["status"],
                         ans.get("message", "").replace("\n", " ")] + ans.get("values", []))
        print(f"{name} {i + 1}/{len(cells)} x={x:g} m={re}+{im}i {ans['status']}",
              file=sys.stderr, flush=True)
    p.stop()


def write(path, head, rows, timeout):
    order = {p: i for i, p in enumerate(PEERS)}
    rows = sorted(rows, key=lambda r: (order.get(r[0], 9), float(r[3]), float(r[4]), float(r[2])))
    with open(path + ".tmp", "w", newline="") as f:
        f.write("# Made by: nice -n 10 ~/.cache/glory/venv/bin/python bench/stability/peers.py"
                f" --timeout {timeout:g}\n")
        w = csv.writer(f)
        w.writerow(head)
        w.writerows(rows)
    os.replace(path + ".tmp", path)


def main():
    import threading

    ap = argparse.ArgumentParser()
    ap.add_argument("--worker")
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--peers", default=",".join(PEERS))
    ap.add_argument("--oracle", default=os.path.join(HERE, "oracle.csv"))
    ap.add_argument("--out", default=os.path.join(HERE, "peers.csv"))
    ap.add_argument("--resume", action="store_true",
                    help="keep the rows already in OUT and run only the cells they lack")
    args = ap.parse_args()
    if args.worker:
        worker(args.worker)
        return
    angles, cells = read_oracle(args.oracle)
    cells.sort()
    head = ["peer", "version", "x", "m_re", "m_im", "status", "message", "qext", "qsca", "qback", "g"]
    for a in angles:
        t = f"{a:g}"
        head += [f"s1re_{t}", f"s1im_{t}", f"s2re_{t}", f"s2im_{t}"]
    rows, done = [], set()
    if args.resume and os.path.exists(args.out):
        with open(args.out) as f:
            old = list(csv.reader(line for line in f if not line.startswith("#")))[1:]
        rows = [r for r in old if r]
        done = {(r[0], float(r[2]), float(r[3]), float(r[4])) for r in rows}
    lock = threading.Lock()
    # One thread per peer (each drives its own process), so that the peers run side by side.
    threads = [threading.Thread(target=run_peer,
                                args=(n, cells, angles, args.timeout, done, rows, lock))
               for n in args.peers.split(",")]
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        for t in threads:
            t.join(timeout=30)
        with lock:
            write(args.out, head, rows, args.timeout)
    write(args.out, head, rows, args.timeout)


if __name__ == "__main__":
    main()
