#!/usr/bin/env python3
"""Check the renderer's spectrum -> XYZ -> sRGB path against the colour-science package.

Usage: colour_science.py RUST_JSON

RUST_JSON is written by render/tests/it/colour_science.rs: cases, each a wavelength grid as the
renderer samples it (10 nm and 5 nm), the white the renderer adapts to (the sunlight at the fog),
and test spectra (blackbodies, the solar spectrum, narrow bands, equal energy, a ringing glory-like
spectrum) with the renderer's linear sRGB (its 3 x N matrix, render/colour.rs) and its encoded sRGB
(16-bit PNG samples, render/png.rs; clipped to [0, 1] then encoded).

For each spectrum colour-science computes XYZ on the same samples (CIE 1931 2 degree observer
aligned to the grid, method "Integration", the white as illuminant and the spectrum over the white
as the factor on it, so Y_white = 1), then sRGB with
Bradford adaptation from the white to D65, linear and encoded. Both sides' colours go to CIELAB under
D65 (linear through colour-science's sRGB_to_XYZ; encoded by decoding first) and the check asserts
CIEDE2000 < 0.5 for every spectrum.

Exit status: 0 all good, 1 a disagreement, 3 colour-science (or numpy) not importable.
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
D65 = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]


def lab_of_srgb(rgb, decode):
    xyz = colour.sRGB_to_XYZ(
        np.asarray(rgb, dtype=float),
        illuminant=D65,
        chromatic_adaptation_transform=None,
        apply_cctf_decoding=decode,
    )
    return colour.XYZ_to_Lab(xyz, D65)


def main(path):
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    failures = 0
    worst = 0.0
    for case in doc["cases"]:
        grid = np.asarray(case["grid_nm"], dtype=float)
        step = grid[1] - grid[0]
        if not np.allclose(np.diff(grid), step):
            raise SystemExit("colour_science.py: expects a uniform grid")
        shape = colour.SpectralShape(grid[0], grid[-1], step)
        cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape)
        white = colour.SpectralDistribution(dict(zip(grid, case["white"])), name="white")

        white_values = np.asarray(case["white"], dtype=float)

        def xyz_of(values):
            # sd_to_XYZ takes a reflectance-like factor on the illuminant: the spectrum over the
            # white, X = sum (S/W) W xbar / sum W ybar.
            sd = colour.SpectralDistribution(dict(zip(grid, np.asarray(values) / white_values)))
            return colour.sd_to_XYZ(sd, cmfs, illuminant=white, method="Integration") / 100.0

        white_xy = colour.XYZ_to_xy(xyz_of(case["white"]))
        for spec in case["spectra"]:
            xyz = xyz_of(spec["values"])
            linear_py = colour.XYZ_to_sRGB(
                xyz,
                illuminant=white_xy,
                chromatic_adaptation_transform="Bradford",
                apply_cctf_encoding=False,
            )
            encoded_py = colour.models.eotf_inverse_sRGB(np.clip(linear_py, 0.0, 1.0))
            de_lin = float(
                colour.delta_E(
                    lab_of_srgb(spec["linear"], False), lab_of_srgb(linear_py, False), method="CIE 2000"
                )
            )
            de_enc = float(
                colour.delta_E(
                    lab_of_srgb(spec["encoded"], True), lab_of_srgb(encoded_py, True), method="CIE 2000"
                )
            )
            worst = max(worst, de_lin, de_enc)
            ok = de_lin < DE_MAX and de_enc < DE_MAX
            failures += not ok
            print(
                f"{'ok  ' if ok else 'FAIL'} {case['name']}/{spec['name']}: ΔE2000 linear {de_lin:.2e}, "
                f"encoded {de_enc:.2e} (linear sRGB py {np.round(linear_py, 5)}, rs {np.round(spec['linear'], 5)})"
            )
    print(f"worst ΔE2000 {worst:.3e}")
    if failures:
        print(f"{failures} spectrum(s) disagree", file=sys.stderr)
        return 1
    print("the renderer's colours agree with colour-science")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    sys.exit(main(sys.argv[1]))
