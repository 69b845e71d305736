"""DISORT (nanodisort: the cdisort C code) on glory's Legendre export.

argv: COARSE.json FINE.json, two exports (glory lut export --to legendre) of the same droplets.
Checks, for a slab of optical depth 4 (sun at 60 deg, black surface), NSTR = 8, 16, 32:
  1. the coarse table's moments give the fluxes that the fine table's give (rel. 1e-3);
  2. the export's own delta-M (f, chi', tau', omega'), handed to DISORT with its truncation
     off (no moment NSTR), gives DISORT's delta-M fluxes from the full moments (rel. 1e-6).
Prints one line per case; exits non-zero on any failure.
"""
import json
import sys

import numpy as np
import nanodisort as nd

TAU, MU0 = 4.0, 0.5


def fluxes(pmom, tau, ssa, nstr):
    s = nd.DisortState()
    s.nstr = nstr
    s.nlyr = 1
    s.nmom = len(pmom) - 1
    s.ntau = 2
    s.numu = 0
    s.nphi = 0
    s.usrtau = True
    s.usrang = False
    s.onlyfl = True
    s.lamber = True
    s.planck = False
    s.quiet = True
    s.allocate()
    s.dtauc = np.array([tau])
    s.ssalb = np.array([ssa])
    s.pmom = np.asarray(pmom, float).reshape(-1, 1)
    s.utau = np.array([0.0, tau])
    s.fbeam = 1.0
    s.umu0 = MU0
    s.phi0 = 0.0
    s.albedo = 0.0
    s.fisot = 0.0
    s.solve()
    # Reflected at the top, transmitted (direct + diffuse) at the bottom.
    return np.array([s.flup[0], s.rfldir[1] + s.rfldn[1]])


def main():
    coarse = json.load(open(sys.argv[1]))
    fine = json.load(open(sys.argv[2]))
    bad = 0
    for wc, wf, ssa in zip(coarse["wavelengths"], fine["wavelengths"], coarse["ssa"]):
        for nstr in (8, 16, 32):
            a = fluxes(wc["moments"], TAU, ssa, nstr)
            b = fluxes(wf["moments"], TAU, ssa, nstr)
            e1 = np.max(np.abs(a / b - 1))
            # Delta-M by hand: f = chi_N, chi' = (chi - f)/(1 - f), tau' = (1 - w f) tau,
            # w' = (1 - f) w / (1 - w f); DISORT then finds PMOM(NSTR) = 0 and truncates nothing.
            chi = np.asarray(wc["moments"])
            f = chi[nstr]
            assert abs(f - (wc["delta_m_f"] if nstr == coarse["streams"] else f)) < 1e-12
            cp = (chi[:nstr] - f) / (1 - f)
            if nstr == coarse["streams"]:
                assert np.allclose(cp, wc["delta_m_moments"], atol=1e-12), "delta-M moments"
            c = fluxes(np.append(cp, 0.0), (1 - ssa * f) * TAU, (1 - f) * ssa / (1 - ssa * f), nstr)
            e2 = np.max(np.abs(c / a - 1))
            ok = e1 < 1e-3 and e2 < 1e-6
            bad += not ok
            print(
                f"{wc['wavelength_nm']} nm NSTR {nstr}: up {a[0]:.6f} down {a[1]:.6f}; "
                f"coarse vs fine {e1:.2e}; own delta-M vs DISORT's {e2:.2e} {'ok' if ok else 'FAIL'}"
            )
    sys.exit(1 if bad else 0)


main()
