"""glory's libRadtran water-cloud file, read by netCDF4-python and by xarray.

argv: INPUT.json with the file's path and the values it must hold (ext per LWC, ssa, g per
[reff][wavelength]). Checks what libRadtran's reader (read_mie_table, cloud.c) requires: the
dimensions and variables of the mie tool's layout, theta from 180 deg first, pmom[0] = 1 to float
precision, an equidistant reff grid, nmom below nmommax; and that the numbers are the table's:
ext, ssa, gg, pmom[1]/3 = g, phase normalised (1/2 int P dmu = 1).
"""
import json
import sys

import numpy as np
import netCDF4
import xarray as xr

inp = json.load(open(sys.argv[1]))
bad = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        bad.append(what)


with netCDF4.Dataset(inp["path"]) as ds:
    check(ds.data_model in ("NETCDF3_64BIT_OFFSET", "NETCDF3_CLASSIC"), f"data model {ds.data_model}")
    for d in ("nlam", "nmommax", "nphamat", "nreff", "nthetamax", "nrho"):
        check(d in ds.dimensions, f"dimension {d}")
    for v, dims in {
        "wavelen": ("nlam",), "reff": ("nreff",), "ext": ("nlam", "nreff"), "ssa": ("nlam", "nreff"),
        "gg": ("nlam", "nreff"), "nmom": ("nlam", "nreff", "nphamat"),
        "pmom": ("nlam", "nreff", "nphamat", "nmommax"), "ntheta": ("nlam", "nreff", "nphamat"),
        "theta": ("nlam", "nreff", "nphamat", "nthetamax"),
        "phase": ("nlam", "nreff", "nphamat", "nthetamax"),
    }.items():
        check(v in ds.variables and ds.variables[v].dimensions == dims, f"variable {v}{dims}")
    check(ds.variables["wavelen"].units == "micrometer", "wavelen in micrometer")
    check(int(ds.version) == 20110916, "version 20110916")
    wl = ds["wavelen"][:]
    check(np.allclose(wl, inp["wavelengths_um"]), f"wavelen {wl}")
    reff = ds["reff"][:]
    check(np.allclose(reff, inp["reff_um"]), f"reff {reff}")
    check(np.allclose(np.diff(reff), reff[1] - reff[0], rtol=1e-6), "reff equidistant")
    ext = ds["ext"][:]  # (nlam, nreff)
    check(np.allclose(ext.T, inp["ext"], rtol=1e-12), f"ext per LWC {ext.ravel()}")
    check(np.allclose(ds["ssa"][:].T, inp["ssa"], rtol=1e-12), "ssa")
    check(np.allclose(ds["gg"][:].T, inp["g"], rtol=1e-12), "gg")
    pmom = ds["pmom"][:]
    nmom = ds["nmom"][:]
    check(np.all(np.abs(pmom[..., 0] - 1) <= np.finfo(np.float32).eps), "pmom[0] = 1")
    check(np.all(nmom <= ds.dimensions["nmommax"].size), "nmom <= nmommax")
    check(np.allclose(pmom[:, :, 0, 1].T / 3, inp["g"], atol=2e-3), "pmom[1]/3 = g")
    theta = ds["theta"][:]
    phase = ds["phase"][:]
    check(np.all(theta[..., 0] == 180.0), "theta begins at 180")
    check(np.all(np.diff(theta, axis=-1) < 0), "theta decreasing")
    mu = np.cos(np.radians(theta.astype(float)))
    norm = 0.5 * np.trapezoid(phase, mu, axis=-1)
    check(np.allclose(norm, 1, atol=1e-2), f"1/2 int P dmu = {norm.ravel()}")
    # The Legendre series at the moments' count reproduces the phase function away from the peak.
    l = np.arange(pmom.shape[-1])
    x = mu[0, 0, 0]
    series = np.polynomial.legendre.legval(x, pmom[0, 0, 0])
    sel = np.degrees(np.arccos(x)) > 5
    rel = np.max(np.abs(series[sel] / phase[0, 0, 0][sel] - 1))
    check(rel < 0.05, f"Legendre series vs phase beyond 5 deg: {rel:.2e}")

d = xr.open_dataset(inp["path"])
check(d["pmom"].dims == ("nlam", "nreff", "nphamat", "nmommax"), "xarray reads pmom")
check(np.allclose(d["wavelen"].values, inp["wavelengths_um"]), "xarray reads wavelen")
check(float(d["ext"].isel(nlam=0, nreff=0)) == inp["ext"][0][0], "xarray reads ext")
d.close()
sys.exit(1 if bad else 0)
