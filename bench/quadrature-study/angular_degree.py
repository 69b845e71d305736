"""How smooth the size-averaged P11 is in angle: the lowest Chebyshev degree (in θ over the slice)
that fits the built table at every requested angle within 1e-4 and 1e-5, against the builder's
angle nodes for its largest droplet (the degree its per-radius sums need).

Run: python angular_degree.py   (needs the glory Python package; builds at tolerance 1e-4)
"""
import time

import numpy as np

import glory

ANGLES = "150:180:601"
theta = np.linspace(150.0, 180.0, 601)
t = (theta - 165.0) / 15.0


def lowest_degree(p, target):
    for d in range(10, 601, 5):
        c = np.polynomial.chebyshev.chebfit(t, p, d)
        e = np.max(np.abs(np.polynomial.chebyshev.chebval(t, c) - p) / p)
        if e <= target:
            return d, e
    return None, None


def builder_nodes(x_max):
    """The top band's node count (optics/src/polydisperse/interpolation.rs, `interpolation_nodes`)
    for the orders of the largest droplet, Wiscombe's x + 4.05 x^(1/3) + 2 (the builder's own
    count, trimmed at its cutoff, is within a few orders of it)."""
    n_max = x_max + 4.05 * x_max ** (1 / 3) + 2
    kl = 2 * n_max * np.radians(15.0)
    return int(np.ceil(kl + 12 * kl ** (1 / 3) + 10))


print("r_eff_um v_eff build_cpu_s x_max builder_nodes(capped at 601) degree_1e-4 degree_1e-5")
for reff, veff in [(5, 0.1), (10, 0.1), (10, 0.02), (25, 0.1)]:
    c0 = time.process_time()
    tab = glory.build_table(f"gamma:reff_um={reff},veff={veff}", "550", ANGLES,
                            index=1.333, tolerance=1e-4, cache=False)
    cpu = time.process_time() - c0
    p = np.asarray(tab.p11)[0]
    d4, e4 = lowest_degree(p, 1e-4)
    d5, e5 = lowest_degree(p, 1e-5)
    x_max = 2 * np.pi / 0.55 * tab.key["distribution"]["rmax_um"]
    nodes = min(builder_nodes(x_max), 601)
    print(f"{reff} {veff} {cpu:.1f} {x_max:.0f} {nodes} {d4} ({e4:.1e}) {d5} ({e5:.1e})", flush=True)
