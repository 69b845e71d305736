"""Table.to_xarray and Table.to_netcdf: named dimensions, units, attributes, CF conventions, and
the netCDF file read back by the netCDF library itself and by xarray, with either engine."""

import json

import netCDF4
import numpy as np
import pytest
import xarray as xr

import glory


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    return glory.build_table("gamma:reff_um=6,veff=0.1", [450.0, 550.0, 650.0], "165:180:16",
                             tolerance=1e-2, cache=tmp_path_factory.mktemp("cache"))


def test_dataset_has_named_dimensions_units_and_attributes(table):
    ds = table.to_xarray()
    assert ds.p11.dims == ("wavelength", "scattering_angle")
    assert ds.cext.dims == ("wavelength",)
    assert ds.wavelength.attrs["units"] == "nm"
    assert ds.wavelength.attrs["standard_name"] == "radiation_wavelength"
    assert ds.scattering_angle.attrs["units"] == "degree"
    assert ds.cext.attrs["units"] == "um2" and ds.cback.attrs["units"] == "um2 sr-1"
    assert ds.attrs["Conventions"].startswith("CF-")
    assert ds.attrs["glory_table_id"] == table.id
    assert json.loads(ds.attrs["glory_key"]) == table.key
    assert ds.attrs["reff_um"] == table.moments["reff_um"]
    np.testing.assert_array_equal(ds.p11.values, table.p11)
    np.testing.assert_array_equal(ds.sel(wavelength=550.0).p11.values, table.p11[1])
    mid = ds.p11.interp(scattering_angle=179.5).values
    assert mid.shape == (3,) and np.all(np.isfinite(mid))


@pytest.mark.parametrize("engine", ["netcdf4", "h5netcdf"])
def test_netcdf_round_trip(table, tmp_path, engine):
    path = tmp_path / f"table-{engine}.nc"
    table.to_netcdf(path, engine=engine)
    with netCDF4.Dataset(path) as nc:
        assert nc.Conventions.startswith("CF-")
        assert nc.dimensions["wavelength"].size == 3
        assert nc.dimensions["scattering_angle"].size == 16
        assert nc.variables["p11"].dimensions == ("wavelength", "scattering_angle")
        assert nc.variables["cext"].units == "um2"
        assert "_FillValue" not in nc.variables["p11"].ncattrs()
        np.testing.assert_array_equal(nc.variables["g"][:], table.g)
    back = xr.open_dataset(path)
    try:
        xr.testing.assert_identical(back, table.to_xarray())
    finally:
        back.close()
