"""Brute-force size average with miepython, for optics/tests/it/builder_vs_brute_force.rs.

Reads a JSON request (argv[1]): wavelength_nm, m (real), a Hansen & Travis gamma (r_eff_um, v_eff)
truncated to [r_min_um, r_max_um], angles_deg, radii (count). Writes a JSON answer (argv[2]):
P11 at the angles and C_sca from a midpoint rule with `radii` uniform radii and, to show what that
sampling resolves, the same with half as many radii.

Independent of glory: the gamma density n(r) ∝ r^((1−3v)/v) exp(−r/(r_eff v)) (Hansen & Travis 1974
eq. 2.56) is normalised here over the truncated range, and every sphere comes from miepython's
S1_S2 and single_sphere. miepython's norm='wiscombe' is the unnormalised Bohren & Huffman
amplitude (Qext = 4 Re S(0°)/x², checked below); its norm='bohren' is twice that.
Exit status 3 when miepython or numpy is missing.
"""

import json
import math
import sys

try:
    import numpy as np
    import miepython
except ImportError as e:  # pragma: no cover - reported by the Rust test
    print(f"missing package: {e}", file=sys.stderr)
    sys.exit(3)


def average(req, count):
    lam = req["wavelength_nm"] / 1000.0
    k = 2.0 * math.pi / lam
    m = complex(req["m"], 0.0)
    r_eff, v_eff = req["r_eff_um"], req["v_eff"]
    r0, r1 = req["r_min_um"], req["r_max_um"]
    mu = np.array([math.cos(math.radians(a)) for a in req["angles_deg"]])
    h = (r1 - r0) / count
    radii = r0 + h * (np.arange(count) + 0.5)
    # log of the gamma density, shifted before exponentiating.
    ln_n = (1.0 - 3.0 * v_eff) / v_eff * np.log(radii) - radii / (r_eff * v_eff)
    w = np.exp(ln_n - ln_n.max())
    w /= w.sum()
    # The convention check: the optical theorem at one sphere.
    qext, _, _, _ = miepython.single_sphere(m, k * radii[0], 0, False)
    s0, _ = miepython.S1_S2(m, k * radii[0], np.array([1.0]), norm="wiscombe")
    if abs(4.0 * s0[0].real / (k * radii[0]) ** 2 - qext) > 1e-9 * qext:
        print("miepython's norm='wiscombe' is not the Bohren & Huffman amplitude", file=sys.stderr)
        sys.exit(4)
    i_sum = np.zeros(len(mu))
    csca = 0.0
    for r, wr in zip(radii, w):
        x = k * r
        s1, s2 = miepython.S1_S2(m, x, mu, norm="wiscombe")
        i_sum += wr * (np.abs(s1) ** 2 + np.abs(s2) ** 2) / k**2
        _, qsca, _, _ = miepython.single_sphere(m, x, 0, False)
        csca += wr * qsca * math.pi * r * r
    # P11 = 4π · ½⟨i1 + i2⟩ / ⟨C_sca⟩ with i = |S|²/k².
    p11 = 2.0 * math.pi * i_sum / csca
    return p11.tolist(), csca


def main():
    with open(sys.argv[1]) as f:
        req = json.load(f)
    n = req["radii"]
    p11, csca = average(req, n)
    p11_half, csca_half = average(req, n // 2)
    out = {
        "miepython": miepython.__version__,
        "p11": p11,
        "csca_um2": csca,
        "p11_half": p11_half,
        "csca_um2_half": csca_half,
    }
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
