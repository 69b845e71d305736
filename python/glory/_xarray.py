"""A table as an ``xarray.Dataset`` and as a CF-conventions netCDF file.

xarray (and, for files, netCDF4 or h5netcdf) are optional: ``pip install glory[xarray]``.
"""

from __future__ import annotations

import json

import numpy as np

#: The CF conventions version the datasets follow.
CONVENTIONS = "CF-1.10"

# name in the dataset, Table attribute, dimensions, attributes.
_VARIABLES = [
    ("cext", "cext_um2", ("wavelength",), {
        "units": "um2",
        "long_name": "extinction cross-section per droplet, averaged over the size distribution",
    }),
    ("csca", "csca_um2", ("wavelength",), {
        "units": "um2",
        "long_name": "scattering cross-section per droplet, averaged over the size distribution",
    }),
    ("cabs", "cabs_um2", ("wavelength",), {
        "units": "um2",
        "long_name": "absorption cross-section per droplet, averaged over the size distribution",
    }),
    ("ssa", "ssa", ("wavelength",), {
        "units": "1",
        "long_name": "single-scattering albedo, csca / cext",
    }),
    ("g", "g", ("wavelength",), {
        "units": "1",
        "long_name": "asymmetry parameter, mean cosine of the scattering angle",
    }),
    ("cback", "cback_um2_sr", ("wavelength",), {
        "units": "um2 sr-1",
        "long_name": "differential scattering cross-section at 180 degrees per droplet, "
        "csca * p11(180) / (4 pi)",
    }),
    ("p11", "p11", ("wavelength", "scattering_angle"), {
        "units": "1",
        "long_name": "phase function P11, normalised so that its integral over the sphere is 4 pi",
    }),
    ("dolp", "dolp", ("wavelength", "scattering_angle"), {
        "units": "1",
        "long_name": "degree of linear polarisation, -P12 / P11",
    }),
]


def to_xarray(table):
    """The table as an ``xarray.Dataset``.

    Dimensions ``wavelength`` (nm, vacuum) and ``scattering_angle`` (degree), each a coordinate
    with CF ``standard_name``, ``units`` and ``long_name``; data variables ``cext``, ``csca``,
    ``cabs`` (µm² per droplet), ``ssa``, ``g``, ``cback`` (µm² sr⁻¹ per droplet), ``p11`` and
    ``dolp`` (wavelength × scattering_angle). The dataset's attributes hold the table's id, its
    key (as JSON), the engine version, the tolerance asked for and the error estimated, and the
    size distribution's moments (``reff_um``, ``veff``, …). ``ds.p11.interp(...)`` then
    interpolates, ``ds.sel(wavelength=550)`` selects, as anywhere in xarray.
    """
    import xarray as xr

    coords = {
        "wavelength": ("wavelength", table.wavelengths_nm, {
            "standard_name": "radiation_wavelength",
            "long_name": "vacuum wavelength",
            "units": "nm",
            "axis": "X",
        }),
        "scattering_angle": ("scattering_angle", table.angles_deg, {
            "standard_name": "scattering_angle",
            "long_name": "scattering angle (0 forward, 180 backward)",
            "units": "degree",
        }),
    }
    data = {
        name: (dims, np.asarray(getattr(table, attr)), dict(attrs))
        for name, attr, dims, attrs in _VARIABLES
    }
    moments = table.moments
    attrs = {
        "Conventions": CONVENTIONS,
        "title": "glory droplet scattering table",
        "institution": "glory",
        "source": table.engine_version,
        "references": "Bohren & Huffman (1983), Absorption and Scattering of Light by Small "
        "Particles; Wiscombe (1980), Appl. Opt. 19, 1505; format/SPEC.md of glory",
        "comment": "Lorenz-Mie theory averaged over the size distribution; refractive index "
        "convention m = n + i kappa, kappa >= 0 absorbing",
        "glory_table_id": table.id,
        "glory_key": json.dumps(table.key, sort_keys=True),
        "tolerance": table.tolerance,
        "error_estimate": table.error_estimate,
        "precision": table.precision,
    }
    for k, v in moments.items():
        if v is not None:
            attrs[k] = v
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


def to_netcdf(table, path, engine=None):
    """Write the table as a netCDF file following the CF conventions (:func:`to_xarray`'s dataset,
    without fill values: a table holds no missing values). ``engine`` as in
    ``xarray.Dataset.to_netcdf`` (``"netcdf4"``, ``"h5netcdf"``; default: what is installed)."""
    ds = to_xarray(table)
    encoding = {name: {"_FillValue": None} for name in list(ds.data_vars) + list(ds.coords)}
    ds.to_netcdf(path, engine=engine, encoding=encoding)
