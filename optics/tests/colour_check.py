#!/usr/bin/env python3
"""Check glory-optics' colour science against the colour-science package.

Usage: colour_check.py RUST_JSON

RUST_JSON is written by optics/tests/it/colour.rs (test ``agrees_with_colour_science``): a 1 nm grid
over 360-830 nm, a reference white spectrum (equal energy), test spectra with the XYZ, CIELAB and
sRGB that glory-optics computed, CIEDE2000 values of the Sharma et al. pairs, one Bradford
adaptation and some sRGB encodings.

For each test spectrum colour-science computes XYZ with the CIE 1931 2 degree observer, method
"Integration" and the reference as illuminant, which is the same normalisation as the Rust side
(X = sum S xbar / sum S_ref ybar), then CIELAB against the reference white and sRGB with Bradford
adaptation from that white to D65. The check asserts CIEDE2000 < 0.5 between the two for XYZ (as
CIELAB) and for sRGB (decoded, back to XYZ under D65, as CIELAB), and tight agreement for the pure
formulas (CIEDE2000, Bradford, the sRGB transfer function).

Exit status: 0 all good, 1 a disagreement, 3 colour-science (or numpy) not importable.
Needs: pip install colour-science  (pulls numpy; scipy and matplotlib are optional and unused).
"""

import json
import sys
import warnings

# The Rust test runs this only with an interpreter that imports numpy and colour-science.
import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import colour

warnings.simplefilter("ignore")

DE_MAX = 0.5
failures = []


def check(ok, message):
    status = "ok  " if ok else "FAIL"
    print(f"{status} {message}")
    if not ok:
        failures.append(message)


def main(path):
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    grid = np.asarray(doc["grid_nm"], dtype=float)
    step = grid[1] - grid[0]
    if not np.allclose(np.diff(grid), step):
        raise SystemExit("colour_check.py: expects a uniform grid")
    shape = colour.SpectralShape(grid[0], grid[-1], step)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape)
    reference = colour.SpectralDistribution(dict(zip(grid, doc["reference"])), name="reference")

    def xyz_of(values):
        sd = colour.SpectralDistribution(dict(zip(grid, values)))
        return colour.sd_to_XYZ(sd, cmfs, illuminant=reference, method="Integration") / 100.0

    white = xyz_of(doc["reference"])
    white_xy = colour.XYZ_to_xy(white)
    check(
        np.max(np.abs(white - np.asarray(doc["white_xyz"]))) < 1e-5,
        f"reference white XYZ: colour-science {white}, glory {doc['white_xyz']}",
    )

    d65_xy = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
    for spec in doc["spectra"]:
        name = spec["name"]
        xyz_py = xyz_of(spec["values"])
        xyz_rs = np.asarray(spec["xyz"])
        lab_py = colour.XYZ_to_Lab(xyz_py, white_xy)
        lab_rs = np.asarray(spec["lab"])
        de_xyz = float(colour.delta_E(colour.XYZ_to_Lab(xyz_rs, white_xy), lab_py, method="CIE 2000"))
        check(de_xyz < DE_MAX, f"{name}: XYZ ΔE2000 = {de_xyz:.2e} (XYZ py {xyz_py}, rs {xyz_rs})")
        check(
            np.max(np.abs(lab_py - lab_rs)) < 1e-3,
            f"{name}: CIELAB py {lab_py} vs rs {lab_rs}",
        )
        srgb_py = colour.XYZ_to_sRGB(
            xyz_py,
            illuminant=white_xy,
            chromatic_adaptation_transform="Bradford",
            apply_cctf_encoding=True,
        )
        srgb_rs = np.asarray(spec["srgb"])

        def srgb_lab(rgb):
            xyz65 = colour.sRGB_to_XYZ(
                rgb, illuminant=d65_xy, chromatic_adaptation_transform=None, apply_cctf_decoding=True
            )
            return colour.XYZ_to_Lab(xyz65, d65_xy)

        de_rgb = float(colour.delta_E(srgb_lab(srgb_rs), srgb_lab(srgb_py), method="CIE 2000"))
        check(de_rgb < DE_MAX, f"{name}: sRGB ΔE2000 = {de_rgb:.2e} (sRGB py {srgb_py}, rs {srgb_rs})")

    worst = 0.0
    for pair in doc["lab_pairs"]:
        de = float(colour.delta_E(np.asarray(pair["lab1"]), np.asarray(pair["lab2"]), method="CIE 2000"))
        worst = max(worst, abs(de - pair["de2000"]))
    check(worst < 1e-9, f"CIEDE2000 of {len(doc['lab_pairs'])} pairs: max |py − rs| = {worst:.1e}")

    b = doc["bradford"]
    adapted = colour.chromatic_adaptation(
        np.asarray(b["xyz"]),
        np.asarray(b["source_white"]),
        np.asarray(b["target_white"]),
        method="Von Kries",
        transform="Bradford",
    )
    diff = float(np.max(np.abs(adapted - np.asarray(b["adapted"]))))
    check(diff < 1e-9, f"Bradford adaptation: max |py − rs| = {diff:.1e}")

    enc = np.asarray(doc["encode"])
    py_enc = colour.models.eotf_inverse_sRGB(enc[:, 0])
    diff = float(np.max(np.abs(py_enc - enc[:, 1])))
    check(diff < 1e-12, f"sRGB encoding: max |py − rs| = {diff:.1e}")

    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        return 1
    print("all colour-science checks passed")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    sys.exit(main(sys.argv[1]))
