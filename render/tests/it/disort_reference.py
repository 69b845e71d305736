"""CDISORT (through the nanodisort bindings) for a homogeneous slab over a black ground, lit by a
collimated sun: the reference for the renderer's multiple scattering.

Reads JSON from the file named by its argument: {"nstr": 32, "cases": [{"tau", "ssa", "moments": [chi_0..chi_L], "mu0",
"views": [[mu, phi_deg], ...]}]} with phi measured from the sun's beam (0: away from the sun, as
DISORT's). The phase function goes in as all its Legendre moments (normalised, chi_0 = 1), with
delta-M (DISORT's own: f = chi_nstr) and the Nakajima-Tanaka intensity correction (the old one),
so DISORT's radiance is REST + ssa P(theta) / (4 (1 - ssa f)) mu0/(mu + mu0)
(1 - exp(-tau* (1/mu + 1/mu0))), tau* = (1 - ssa f) tau, with P the Legendre sum of the moments
given (checked: REST does not change with the number of moments). The phase function of that term
is then taken from the table itself ("angles_deg", "p11", linear in angle), as if DISORT had been
given infinitely many moments. Writes JSON: per case "total" (pi L / E toward each view), "rest"
(all but that term) and "flux" (reflected over incident flux).
"""

import json
import sys

import nanodisort as nd
import numpy as np
from numpy.polynomial import legendre


def solve(case, nstr):
    chi = np.asarray(case["moments"], dtype=float)
    nmom = len(chi) - 1
    views = np.asarray(case["views"], dtype=float).reshape(-1, 2)
    mu0 = float(case["mu0"])
    tau = float(case["tau"])
    ssa = float(case["ssa"])
    out_total = []
    out_rest = []
    flux = None
    # DISORT wants increasing user cosines and azimuths; one solve per view keeps it simple.
    for mu, phi in views:
        s = nd.DisortState()
        s.nstr = nstr
        s.nlyr = 1
        s.nmom = nmom
        s.ntau = 1
        s.numu = 1
        s.nphi = 1
        s.nphase = 0
        s.usrtau = True
        s.usrang = True
        s.lamber = True
        s.planck = False
        s.onlyfl = False
        s.quiet = True
        s.intensity_correction = True
        s.old_intensity_correction = True
        s.allocate()
        s.pmom[:, 0] = chi
        s.dtauc[:] = [tau]
        s.ssalb[:] = [ssa]
        s.utau[:] = [0.0]
        s.umu[:] = [mu]
        s.phi[:] = [phi]
        s.fbeam = np.pi
        s.umu0 = mu0
        s.phi0 = 0.0
        s.albedo = 0.0
        s.solve()
        flux = float(s.flup[0]) / (mu0 * np.pi)
        # The intensity-corrected first order of these moments, then of the table.
        c = -mu * mu0 + np.sqrt(1 - mu * mu) * np.sqrt(1 - mu0 * mu0) * np.cos(np.radians(phi))
        f = chi[nstr]
        ts = (1 - ssa * f) * tau
        e = -np.expm1(-ts * (1 / mu + 1 / mu0)) if np.isfinite(tau) else 1.0
        geometry = ssa / (4 * (1 - ssa * f)) * mu0 / (mu + mu0) * e
        p_moments = legendre.legval(c, (2 * np.arange(nmom + 1) + 1) * chi)
        theta = np.degrees(np.arccos(np.clip(c, -1, 1)))
        p_table = np.interp(theta, case["angles_deg"], case["p11"])
        rest = s.uu[0, 0, 0] - geometry * p_moments
        out_rest.append(float(rest))
        out_total.append(float(rest + geometry * p_table))
    return {"total": out_total, "rest": out_rest, "flux": flux}


def main():
    with open(sys.argv[1]) as f:
        req = json.load(f)
    nstr = int(req.get("nstr", 32))
    json.dump({"cases": [solve(c, nstr) for c in req["cases"]]}, sys.stdout)


if __name__ == "__main__":
    main()
