"""How much light the observer's shadow takes from the antisolar point of the `fog` preset: a
backward Monte Carlo along the antisolar ray (next-event estimates towards the sun at every order,
blocked where the silhouette hides the sun) against glory's model, which shadows the first order and
the forward peak's share f that travels with the beam (Nakajima-Tanaka, light.rs) and leaves the
rest of the multiply scattered light unshadowed.

    python shadow_mc.py INPUT.json [PATHS]

INPUT.json is render/examples/mitsuba_input.rs's output (550 nm, whole-sphere P11, beta, the scene).
A point sun, as there: its umbra never ends, so this is the shadow at its strongest. Prints the
radiance pi L / E at the antisolar point without and with the shadow, by order, and what shadowing
the forward peak's share with the beam would take (glory's renderer takes the first order alone:
light.rs, "The shadow").
"""

import json
import sys

import numpy as np
from numpy.polynomial import legendre


def direction(elev, azim):
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.sin(a), np.cos(e) * np.cos(a), np.sin(e)])


def main():
    req = json.load(open(sys.argv[1]))
    n_paths = int(sys.argv[2]) if len(sys.argv) > 2 else 400_000
    rng = np.random.default_rng(1)
    sun = direction(req["sun_elevation_deg"], req["sun_azimuth_deg"])
    v = -sun
    top, depth = req["top_below_eye_m"], req["depth_m"]
    beta, ssa = req["beta_per_m"], req["ssa"]
    ang = np.array(req["angles_deg"])
    p11 = np.array(req["p11"])
    # The phase function on a fine grid of cos(theta), its CDF for sampling.
    mu = np.linspace(-1, 1, 200_001)
    p = np.interp(np.degrees(np.arccos(mu)), ang, p11)
    cdf = np.concatenate([[0], np.cumsum((p[1:] + p[:-1]) / 2 * np.diff(mu))])
    norm = cdf[-1] / 2  # (1/2) int P dmu, 1 for a 4 pi normalisation
    cdf /= cdf[-1]

    def phase(c):
        return np.interp(c, mu, p) / norm

    # The silhouette: an ellipse perpendicular to the sun (e1 horizontal, e2 up in that plane).
    s = req["silhouette"]
    h = np.hypot(sun[0], sun[1])
    e1 = np.array([sun[1] / h, -sun[0] / h, 0.0])
    e2 = np.cross(sun, e1)
    e2 = e2 if e2[2] > 0 else -e2
    centre = np.array([0, 0, -s["centre_below_eye_m"]])
    a, b = s["width_m"] / 2, s["height_m"] / 2 * h

    def blocked(x):
        q = x - centre
        behind = q @ sun < 0
        return behind & ((q @ e1 / a) ** 2 + (q @ e2 / b) ** 2 <= 1)

    def sun_path(x):
        # Transmittance from the fog's top down to x along the sun's rays.
        return np.exp(-beta * np.maximum(-top - x[:, 2], 0) / sun[2])

    # Backward paths from the eye along v into the fog.
    t0 = top / -v[2]
    pos = np.tile(v * t0, (n_paths, 1))
    dirn = np.tile(v, (n_paths, 1))
    w = np.ones(n_paths)
    alive = np.ones(n_paths, bool)
    orders = 200
    free = np.zeros((orders, 2))  # per order: (no shadow, shadow) sums
    for k in range(orders):
        step = rng.exponential(1 / beta, n_paths)
        pos = pos + dirn * step[:, None]
        inside = (pos[:, 2] < -top) & (pos[:, 2] > -top - depth)
        alive &= inside
        if not alive.any():
            break
        c = dirn @ sun  # cos of the scattering angle sunlight -> towards the previous vertex
        contrib = np.where(alive, w * ssa * phase(c) / 4 * sun_path(pos), 0.0)
        free[k, 0] = contrib.sum() / n_paths
        free[k, 1] = np.where(blocked(pos), 0.0, contrib).sum() / n_paths
        # Scatter: a new direction at the sampled angle from the old one.
        cos_t = np.interp(rng.random(n_paths), cdf, mu)
        sin_t = np.sqrt(np.maximum(0, 1 - cos_t**2))
        phi = 2 * np.pi * rng.random(n_paths)
        helper = np.where(np.abs(dirn[:, 2:3]) < 0.9, [[0, 0, 1]], [[1, 0, 0]])
        u1 = np.cross(dirn, helper)
        u1 /= np.linalg.norm(u1, axis=1)[:, None]
        u2 = np.cross(dirn, u1)
        dirn = cos_t[:, None] * dirn + sin_t[:, None] * (
            np.cos(phi)[:, None] * u1 + np.sin(phi)[:, None] * u2
        )
        w = w * ssa
    # pi L / E: the next-event sums are already pi * (phase / 4 pi) per unit irradiance.
    ss = free[0]
    ms = free[1:].sum(axis=0)
    # The first order with the forward peak (light.rs): ssa/(4 (1 - ssa f)) P(180) beta*
    # int (1 - F(s)) exp(-beta* k s) ds along the antisolar ray, k = 2, F the blocked fraction.
    chi = np.array(
        [np.trapezoid(p * legendre.Legendre.basis(l)(mu), mu) / 2 / norm for l in range(17)]
    )
    f = chi[16]
    bstar = beta * (1 - ssa * f)
    sgrid = np.linspace(0, 40 / bstar, 400_001)
    x = v * (t0 + sgrid[:, None])
    kk = 2.0
    g_free = np.trapezoid(np.exp(-bstar * kk * sgrid), sgrid) * bstar
    g_shadow = np.trapezoid(np.where(blocked(x), 0, 1) * np.exp(-bstar * kk * sgrid), sgrid) * bstar
    amp = ssa / (4 * (1 - ssa * f)) * phase(-1.0)
    print(f"paths {n_paths}, delta-M f = chi_16 = {f:.3f}")
    print(f"Monte Carlo, first order:   {ss[0]:.4f} without the shadow, {ss[1]:.4f} with")
    print(f"Monte Carlo, orders >= 2:   {ms[0]:.4f} without the shadow, {ms[1]:.4f} with")
    print(f"Monte Carlo, the shadow takes {ss[0] + ms[0] - ss[1] - ms[1]:.4f} "
          f"of {ss[0] + ms[0]:.4f}")
    print(f"shadowing the forward peak's share too would take {amp * (g_free - g_shadow):.4f} "
          f"({amp * g_free:.4f} -> {amp * g_shadow:.4f}); glory takes the first order alone")


if __name__ == "__main__":
    main()
