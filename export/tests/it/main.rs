//! The exports checked by the programs that read them: DISORT (nanodisort) on the Legendre moments,
//! netCDF4 and xarray on the libRadtran file, Mitsuba 3 on the tabphase media, and the OpenEXR
//! textures read back. A test that needs a Python package goes through `glory-testkit`: without it
//! the test says so in one line and passes (under `GLORY_REQUIRE_ALL=1` it fails).

mod disort;
mod libradtran;
mod mitsuba;
mod support;
mod texture;
