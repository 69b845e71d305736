#!/usr/bin/env python3
"""Check the cell-averaged colour of coarse wavelength grids against colour-science at 1 nm.

Usage: colour_cells.py RUST_JSON

RUST_JSON is written by optics/tests/it/colour.rs (test ``coarse_grids_keep_the_colour_of_flat_light_and_sunlight``):
the ASTM G173 extraterrestrial spectrum at 1 nm over 380-780 nm, and for several uniform grids over
the same span the XYZ that glory-optics gives an equal-energy spectrum and the sunlight on that grid,
twice: with each sample standing for its grid cell (CMFs integrated over the cell, the sun averaged
over it: ``SpectralIntegrator::cell_mean`` and ``SolarSpectrum::cell_means``) and point-sampled
(trapezoid rule on the CMFs and the sun at the grid's wavelengths).

colour-science computes the reference XYZ of both lights at 1 nm over 380-780 nm (its CIE 1931 2
degree observer, trapezoid on the 1 nm samples, the same k for both). Each colour is compared by
CIEDE2000 under D65 after scaling to Y = 1 (so only chromaticity counts). The check asserts that
the cell-averaged colours are within DE_CELL of the reference at every spacing and that the flat
spectrum's is exact to rounding; the point-sampled errors are printed beside them.

Exit status: 0 all good, 1 a disagreement, 3 colour-science (or numpy) not importable.
"""

import json
import sys
import warnings

import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import colour

warnings.simplefilter("ignore")

DE_CELL = 0.2
D65 = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]


def lab(xyz):
    xyz = np.asarray(xyz, dtype=float)
    return colour.XYZ_to_Lab(xyz / xyz[1] * 0.5, D65)


def main(path):
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    fine = np.asarray(doc["fine_nm"], dtype=float)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(
        colour.SpectralShape(fine[0], fine[-1], 1.0)
    )
    xbar = cmfs.values  # (n, 3) on the 1 nm grid

    def xyz_1nm(values):
        v = np.asarray(values, dtype=float)[:, None] * xbar
        return np.trapezoid(v, fine, axis=0)

    refs = {"flat": xyz_1nm(np.ones_like(fine)), "sun": xyz_1nm(doc["etr_1nm"])}
    failures = 0
    for g in doc["grids"]:
        for light in ("flat", "sun"):
            ref = refs[light]
            de_cell = float(colour.delta_E(lab(g[light]["cell"]), lab(ref), method="CIE 2000"))
            de_point = float(colour.delta_E(lab(g[light]["point"]), lab(ref), method="CIE 2000"))
            limit = 1e-6 if light == "flat" else DE_CELL
            ok = de_cell < limit
            failures += not ok
            print(
                f"{'ok  ' if ok else 'FAIL'} {g['step_nm']:>4} nm {light:<4}: ΔE2000 cell-averaged "
                f"{de_cell:.2e} (limit {limit:.0e}), point-sampled {de_point:.2e}"
            )
    if failures:
        print(f"{failures} colour(s) off", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    sys.exit(main(sys.argv[1]))
