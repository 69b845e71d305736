#!/usr/bin/env python3
"""Arbitrary-precision Lorenz-Mie for a homogeneous sphere: the oracle of the stability map.

Textbook formulas only, evaluated in mpmath at a chosen number of significant digits:

* aₙ, bₙ by Bohren & Huffman (1983) eq. 4.88,
      aₙ = [(Dₙ(mx)/m + n/x) ψₙ(x) − ψₙ₋₁(x)] / [(Dₙ(mx)/m + n/x) ξₙ(x) − ξₙ₋₁(x)],
      bₙ = [(m Dₙ(mx) + n/x) ψₙ(x) − ψₙ₋₁(x)] / [(m Dₙ(mx) + n/x) ξₙ(x) − ξₙ₋₁(x)],
  with ξₙ = ψₙ − iχₙ;
* Dₙ(z) = ψₙ'(z)/ψₙ(z) by the downward recurrence Dₙ₋₁ = n/z − 1/(Dₙ + n/z) (BH 4.89) from
  D = 0 at a start order N* far above both the last order kept and |z| (BH's BHMIE starts at
  max(N, |z|) + 15; here the margin grows with |z|^⅓ and with the digits asked for, so that the
  start's error, damped by (ψ_N*/ψₙ)², is below the working precision);
* ψₙ(x) from the same recurrence for Dₙ(x): ψₙ = ψₙ₋₁ / (Dₙ(x) + n/x) (from BH 4.89), ψ₀ = sin x;
  χₙ upward, χₙ = (2n−1)/x χₙ₋₁ − χₙ₋₂, χ₋₁ = −sin x, χ₀ = cos x (BH 4.89; the dominant solution);
* efficiencies Qext, Qsca (BH 4.61, 4.62), g (BH p. 120), Qback = |Σ(2n+1)(−1)ⁿ(aₙ − bₙ)|²/x²;
* S1, S2 (BH 4.74) with πₙ, τₙ by upward recurrence (BH 4.47) and closed forms at 0° and 180°.

Terms are kept until, past n = x, (2n+1)(|aₙ|+|bₙ|) is below 10^-(digits+10) of the largest. The
working precision is the digits asked for plus guard digits for the known cancellations: the
numerators of bₙ lose x² at small x (Rayleigh limit) and those of aₙ lose |m − 1| near m = 1.

Conventions are the project's: m = n + iκ with κ ≥ 0 absorbing, Bohren & Huffman's unnormalised
amplitudes (Qext = 4 Re S(0)/x²).

Used as a module (`sphere(x, m, angles_deg, digits)`) by `generate.py`; run alone it checks itself
against shared/reference/mie_reference.json and against a second precision.
"""

import math
import sys

import mpmath
from mpmath import mp, mpc, mpf


def _log10_abs(v):
    return float(mpmath.log10(abs(v))) if v != 0 else -math.inf


def guard_digits(x, m):
    """Digits the known cancellations cost, plus a margin."""
    g = 12
    if x < 1:
        g += int(math.ceil(-2 * math.log10(x)))
    dm = abs(complex(m) - 1)
    if dm < 1:
        g += int(math.ceil(-math.log10(dm)))
    return g


def n_terms_bound(x, digits):
    """An order past which every term is below 10^-(digits+10) of the largest (checked in `sphere`)."""
    return int(x + 4.0 * (digits + 10) ** (2 / 3) * x ** (1 / 3) + digits + 20)


def start_order(nmax, z_abs, digits):
    """Start of the downward recurrences: far enough above nmax and |z| that (ψ_N*/ψₙ)² < 10^-digits."""
    return int(max(nmax, z_abs) + 4.0 * (digits + 10) ** (2 / 3) * max(z_abs, 1.0) ** (1 / 3)
               + digits + 30)


def log_derivative(z, nmax, nstart):
    """[D₀(z), …, D_nmax(z)] by the downward recurrence from D_nstart = 0."""
    d = mpc(0) if isinstance(z, mpc) else mpf(0)
    out = [None] * (nmax + 1)
    for n in range(nstart, 0, -1):
        nz = n / z
        d = nz - 1 / (d + nz)  # this is D_{n-1}
        if n - 1 <= nmax:
            out[n - 1] = d
    # D_nmax itself when nstart > nmax was stored at n-1 = nmax
    return out


def sphere(x, m, angles_deg=(), digits=40):
    """Everything for one sphere, as mpmath numbers at `digits` significant digits:
    dict(qext, qsca, qback, g, s1, s2, terms)."""
    with mp.workdps(digits + guard_digits(x, m)):
        xm = mpf(x)
        mm = mpc(complex(m))
        z = mm * xm
        nmax = n_terms_bound(x, digits)
        d_mx = log_derivative(z, nmax, start_order(nmax, abs(complex(m)) * x, digits))
        d_x = log_derivative(xm, nmax, start_order(nmax, x, digits))
        sx, cx = mpmath.sin(xm), mpmath.cos(xm)
        psi_prev, psi = cx, sx  # ψ₋₁, ψ₀
        chi_prev, chi = -sx, cx  # χ₋₁, χ₀
        a, b = [], []
        biggest = mpf(0)
        cut = mpf(10) ** (-(digits + 10))
        stopped = False
        for n in range(1, nmax + 1):
            psi_n = psi / (d_x[n] + n / xm)
            chi_n = (2 * n - 1) / xm * chi - chi_prev
            psi_prev, psi = psi, psi_n
            chi_prev, chi = chi, chi_n
            xi = mpc(psi, -chi)
            xi_prev = mpc(psi_prev, -chi_prev)
            pa = d_mx[n] / mm + n / xm
            pb = mm * d_mx[n] + n / xm
            an = (pa * psi - psi_prev) / (pa * xi - xi_prev)
            bn = (pb * psi - psi_prev) / (pb * xi - xi_prev)
            size = (2 * n + 1) * (abs(an) + abs(bn))
            biggest = max(biggest, size)
            a.append(an)
            b.append(bn)
            if n > x and size < cut * biggest:
                stopped = True
                break
        if not stopped:
            raise RuntimeError(f"x={x} m={m}: terms not converged by n={nmax}")
        N = len(a)
        x2 = xm * xm
        sca = mpf(0)
        ext = mpf(0)
        back = mpc(0)
        gs = mpf(0)
        for i in range(N):
            n = i + 1
            an, bn = a[i], b[i]
            w = 2 * n + 1
            ext += w * (an.real + bn.real)
            sca += w * (abs(an) ** 2 + abs(bn) ** 2)
            back += w * (-1) ** n * (an - bn)
            gs += mpf(w) / (n * (n + 1)) * (an * mpmath.conj(bn)).real
            if i + 1 < N:
                gs += mpf(n * (n + 2)) / (n + 1) * (an * mpmath.conj(a[i + 1])
                                                  + bn * mpmath.conj(b[i + 1])).real
        qext = 2 * ext / x2
        qsca = 2 * sca / x2
        g = 4 * gs / (x2 * qsca) if qsca != 0 else mpf(0)
        qback = abs(back) ** 2 / x2
        s1, s2 = [], []
        for deg in angles_deg:
            if deg == 0 or deg == 180:
                sgn = 1 if deg == 0 else -1
                t1 = mpc(0)
                for i in range(N):
                    n = i + 1
                    t1 += mpf(2 * n + 1) / 2 * sgn ** (n - 1) * (a[i] + sgn * b[i])
                s1.append(t1)
                s2.append(t1 * sgn)
                continue
            mu = mpmath.cospi(mpf(deg) / 180)
            p_prev, p = mpf(0), mpf(1)  # π₀, π₁
            t1 = mpc(0)
            t2 = mpc(0)
            for i in range(N):
                n = i + 1
                tau = n * mu * p - (n + 1) * p_prev
                c = mpf(2 * n + 1) / (n * (n + 1))
                t1 += c * (a[i] * p + b[i] * tau)
                t2 += c * (a[i] * tau + b[i] * p)
                p_prev, p = p, ((2 * n + 1) * mu * p - (n + 1) * p_prev) / n
            s1.append(t1)
            s2.append(t2)
        return dict(qext=+qext, qsca=+qsca, qback=+qback, g=+g, s1=s1, s2=s2, terms=N)


def check_published(path, digits=40):
    """Every case of shared/reference/mie_reference.json within its stated tolerance; returns the
    number of cases and the worst error relative to each case's tolerance."""
    import json

    with open(path) as f:
        cases = json.load(f)["cases"]
    worst = 0.0
    for c in cases:
        angles = c.get("angles_deg", [])
        r = sphere(c["x"], complex(c["m_re"], c["m_im"]), angles, digits)
        tol_back = c.get("tol_back")
        for k in ("qext", "qsca", "g", "qback"):
            if k not in c:
                continue
            tol = tol_back if (k == "qback" and tol_back) else c["tol_q"]
            err = abs(float(r[k]) - c[k]) / abs(c[k])
            worst = max(worst, err / tol)
            if err > tol:
                raise AssertionError(f"{c['id']}: {k} = {float(r[k])!r}, published {c[k]} ({err:.2e})")
        for key in ("s1", "s2"):
            if key not in c or not angles:
                continue
            ref = [complex(*v) for v in c[key]]
            scale = max(abs(v) for v in ref)
            for a, v, deg in zip(r[key], ref, angles):
                tol = tol_back if (deg == 180 and tol_back) else c["tol_s"]
                err = abs(complex(a) - v) / scale
                worst = max(worst, err / tol)
                if err > tol:
                    raise AssertionError(f"{c['id']}: {key}({deg}) = {complex(a)}, published {v} ({err:.2e})")
    return len(cases), worst


def main():
    import os

    here = os.path.dirname(os.path.abspath(__file__))
    ref = os.environ.get("GLORY_SHARED", os.path.join(here, "..", "..", "..", "shared"))
    path = os.path.join(ref, "reference", "mie_reference.json")
    n, worst = check_published(path)
    print(f"published cases: {n}, all within tolerance (worst at {worst:.2f} of its tolerance)")
    # Two precisions over a few hard cells: tiny x, m near 1, large |m|, large x.
    for x, m in [(1e-6, 1.0001), (1e-6, 10 + 10j), (0.5, 0.5), (30.0, 1.01 + 1e-3j),
                 (1000.0, 10 + 10j), (1000.0, 1.33)]:
        a = sphere(x, m, (0, 90, 179, 180), 40)
        b = sphere(x, m, (0, 90, 179, 180), 60)
        worst = max(abs(a[k] - b[k]) / abs(b[k]) for k in ("qext", "qsca", "qback"))
        for key in ("s1", "s2"):
            scale = max(abs(s) for s in b[key])
            worst = max([worst] + [abs(p - q) / scale for p, q in zip(a[key], b[key])])
        digits = -float(mpmath.log10(worst)) if worst else 60
        print(f"x={x:g} m={m}: 40 and 60 digits agree to {digits:.1f} digits")
        if digits < 25:
            sys.exit(f"x={x:g} m={m}: only {digits:.1f} digits agree")


if __name__ == "__main__":
    main()
