"""glory: exact Lorenz–Mie scattering, droplet lookup tables and pictures of the glory.

* :func:`mie` — efficiencies, g and the amplitudes S1, S2 of spheres, vectorised over x;
* :func:`build_table`, :func:`open_table`, :class:`Client` — size-averaged droplet tables
  (built here, read from a ``.glorylut`` file, or fetched from a glory server), as :class:`Table`
  objects whose arrays are numpy arrays, with :meth:`Table.to_xarray` and :meth:`Table.to_netcdf`;
* :func:`export` and :meth:`Table.export` — tables in the formats of ``glory lut export``
  (Legendre moments with δ-M, libRadtran netCDF, Mitsuba 3 tabphase, OpenEXR textures);
* :func:`render` — a picture of the glory, as linear floats and as sRGB.

Conventions (the same in every function): m = n + iκ with κ ≥ 0 absorbing; S1, S2 of Bohren &
Huffman (1983) eq. 4.74, unnormalised; P11 normalised so that ∫ P11 dΩ = 4π; wavelengths in
vacuum, nm; radii µm; angles degrees. Computations run in Rust with the GIL released.
Errors are :class:`GloryError` (bad input: :class:`InvalidInputError`, a ``ValueError``), with
the ``glory`` command line's one-line messages.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, NamedTuple, Optional, Sequence, Union

import numpy as np

from . import _glory
from ._errors import GloryError, InvalidInputError, ServerError, TableFileError
from ._glory import ENGINE_VERSION, FORMAT_VERSION, Table
from ._export import FORMATS as EXPORT_FORMATS, export
from ._mie import MieResult, mie

__version__ = "0.1.0"

__all__ = [
    "mie",
    "MieResult",
    "build_table",
    "open_table",
    "table_id",
    "Client",
    "Table",
    "export",
    "EXPORT_FORMATS",
    "render",
    "Picture",
    "GloryError",
    "InvalidInputError",
    "ServerError",
    "TableFileError",
    "ENGINE_VERSION",
    "FORMAT_VERSION",
]

Grid = Union[str, Sequence[float], np.ndarray]
Progress = Optional[Callable[[float], Any]]


def _grid(v):
    if isinstance(v, str):
        return v
    return np.asarray(v, dtype=np.float64).reshape(-1).tolist()


def _index(v):
    if isinstance(v, (str, dict)):
        return v
    if isinstance(v, (complex, float, int, np.number)):
        c = complex(v)
        return {"kind": "constant", "re": c.real, "im": c.imag}
    return v


def _number(v):
    return None if v is None else float(v)


def _spec(distribution, wavelengths_nm, angles_deg, index, temperature_c, medium_index,
          tolerance, precision):
    return (
        distribution,
        _grid(wavelengths_nm),
        _grid(angles_deg),
        _index(index),
        _number(temperature_c),
        _number(medium_index),
        _number(tolerance),
        precision,
    )


def _cache_dir(cache):
    if cache is True or cache is False or cache is None:
        return bool(cache), None
    return True, os.fspath(cache)


def build_table(
    distribution: Union[str, dict],
    wavelengths_nm: Grid,
    angles_deg: Grid,
    index: Union[str, complex, dict] = "water",
    *,
    temperature_c: Optional[float] = None,
    medium_index: Optional[float] = None,
    tolerance: float = 1e-3,
    precision: str = "f32",
    progress: Progress = None,
    cache: Union[bool, str, os.PathLike] = True,
) -> Table:
    """Build a size-averaged droplet table on this machine's cores (or take it from the cache).

    Parameters
    ----------
    distribution : str or dict
        The droplet number size distribution n(r), as ``glory lut build --distribution`` takes it:
        ``"gamma:reff_um=10,veff=0.1"`` (Hansen & Travis 1974, eq. 2.56),
        ``"modgamma:rc_um=R,alpha=A,gamma=G"`` (Deirmendjian 1969),
        ``"lognormal:rg_um=5,sigma_g=1.2"``, ``"mono:r_um=10"``, ``"preset:fog"`` …, or the
        key's structured form as a dict (``{"kind": "gamma", "reff_um": 10, "veff": 0.1,
        "rmin_um": …, "rmax_um": …}``, format/SPEC.md §7.1). Without a radius range the tails are
        cut where they carry less than a tenth of the tolerance.
    wavelengths_nm, angles_deg : str or array_like of float
        Vacuum wavelengths (nm) and scattering angles (degrees, 0–180), strictly increasing:
        ``"START:STOP:COUNT"``, ``"A,B,C"``, or numbers.
    index : str, complex or dict
        ``"water"`` (IAPWS R9-97 + Hale & Querry at ``temperature_c``, default 10 °C), a complex
        number or ``"RE+IMi"`` (κ ≥ 0 absorbs), or ``{"kind": "constant", "re": …, "im": …}``.
    medium_index : float, optional
        Real index N of the medium (x = 2π r N / λ; m relative = m / N). Default 1.
    tolerance : float
        Relative accuracy of P11 at every angle and of the cross-sections, 1e-6 to 0.1.
    precision : {"f32", "f64"}
        Storage precision of the table's file.
    progress : callable, optional
        Called as ``progress(fraction)`` from the computing threads, fraction in [0, 1] going up
        in steps of at least 0.005. An exception it raises stops the calls and is raised once
        the computation ends.
    cache : bool or path
        The table cache shared with the ``glory`` command line (``$GLORY_CACHE_DIR``, else
        ``~/.cache/glory/tables``); a path for another directory; False for none.

    Returns
    -------
    Table
        ⟨C_ext⟩, ⟨C_sca⟩, ⟨C_abs⟩ (µm² per droplet), albedo, g, backscatter per wavelength; P11
        and DoLP per wavelength and angle: averages over n(r) of the Lorenz–Mie quantities by
        adaptive Gauss–Kronrod (7, 15) panels in radius, refined until the summed error estimate
        is below ``tolerance`` (``Table.error_estimate`` says what was reached).

    Raises
    ------
    InvalidInputError
        A parameter outside its range (before any work), with the CLI's message.
    """
    use_cache, cache_dir = _cache_dir(cache)
    return _glory.get_table(
        *_spec(distribution, wavelengths_nm, angles_deg, index, temperature_c, medium_index,
               tolerance, precision),
        progress, None, use_cache, cache_dir,
    )


def table_id(
    distribution: Union[str, dict],
    wavelengths_nm: Grid,
    angles_deg: Grid,
    index: Union[str, complex, dict] = "water",
    *,
    temperature_c: Optional[float] = None,
    medium_index: Optional[float] = None,
    tolerance: float = 1e-3,
    precision: str = "f32",
) -> str:
    """The id of the table :func:`build_table` would return for these arguments (the hash of its
    canonical key, format/SPEC.md §7), computed without building it."""
    return _glory.table_id(
        *_spec(distribution, wavelengths_nm, angles_deg, index, temperature_c, medium_index,
               tolerance, precision)
    )


def open_table(path: Union[str, os.PathLike]) -> Table:
    """Read a ``.glorylut`` file (format/SPEC.md), checking its checksum, structure and id.

    Raises ``FileNotFoundError`` (or another ``OSError``) when the file cannot be read, and
    :class:`TableFileError` when it is not a valid table."""
    return _glory.open_table(os.fspath(path))


class Client:
    """A glory server (``glory-server``): tables by request or by id, the server's jobs followed
    for long computations, retried while it is busy, kept in the local cache.

    >>> client = glory.Client("http://127.0.0.1:8080")          # doctest: +SKIP
    >>> t = client.table("gamma:reff_um=10,veff=0.1", "380:780:41", "150:180:601")  # doctest: +SKIP
    """

    def __init__(self, url: str, *, cache: Union[bool, str, os.PathLike] = True):
        _glory.check_server(url)
        self.url = url
        self._cache = _cache_dir(cache)

    def __repr__(self) -> str:
        return f"glory.Client({self.url!r})"

    def table(
        self,
        distribution: Union[str, dict, None] = None,
        wavelengths_nm: Optional[Grid] = None,
        angles_deg: Optional[Grid] = None,
        index: Union[str, complex, dict] = "water",
        *,
        id: Optional[str] = None,
        temperature_c: Optional[float] = None,
        medium_index: Optional[float] = None,
        tolerance: float = 1e-3,
        precision: str = "f32",
        progress: Progress = None,
    ) -> Table:
        """The table of a request (arguments as for :func:`build_table`) or, with ``id=``, the
        table of that id: from the local cache, else from the server (``POST /v1/luts``, then its
        job followed, or ``GET /v1/luts/{id}``). ``progress(fraction)`` follows the server's job.

        Raises :class:`ServerError` when the server cannot be reached, stays busy or fails, and
        :class:`InvalidInputError` for a bad request (checked here before anything is sent)."""
        use_cache, cache_dir = self._cache
        if id is not None:
            if distribution is not None or wavelengths_nm is not None or angles_deg is not None:
                raise InvalidInputError("id: give either id or a request, not both")
            return _glory.get_table_by_id(id, self.url, progress, use_cache, cache_dir)
        if distribution is None or wavelengths_nm is None or angles_deg is None:
            raise InvalidInputError(
                "give distribution, wavelengths_nm and angles_deg, or id"
            )
        return _glory.get_table(
            *_spec(distribution, wavelengths_nm, angles_deg, index, temperature_c, medium_index,
                   tolerance, precision),
            progress, self.url, use_cache, cache_dir,
        )

    def family(
        self,
        reff_um: Union[str, Sequence[float]],
        wavelengths_nm: Grid,
        angles_deg: Grid,
        veff: Union[str, float, Sequence[float]] = 0.1,
        index: Union[str, complex, dict] = "water",
        *,
        interpolation_tolerance: float = 0.01,
        temperature_c: Optional[float] = None,
        medium_index: Optional[float] = None,
        tolerance: float = 1e-3,
        precision: str = "f32",
        progress: Progress = None,
    ) -> dict:
        """A table family built by the server (``POST /v1/luts`` with ``family``, as ``glory lut
        build --family-reff-um`` takes it): gamma droplets (Hansen & Travis 1974, eq. 2.56) over
        the r_eff range ``reff_um`` (``(MIN, MAX)`` or ``"MIN:MAX"``, µm), one grid per ``veff``,
        bisected until linear interpolation in r_eff between neighbours is within
        ``interpolation_tolerance`` on the efficiency, the albedo, g and P11 at every wavelength
        and angle. The other arguments are every member's, as for :func:`build_table`.

        Returns the manifest (``glory-family/1``) as a dict: ``id``, ``reff_range_um``, and
        ``rows``, one per v_eff, each with ``veff``, ``reff_um``, ``member_ids`` and
        ``worst_accepted_error``. Each member is a table: ``client.table(id=...)``.
        ``progress(fraction)`` follows the server's job.

        >>> m = client.family((8, 12), "500:600:3", "170:180:11")        # doctest: +SKIP
        >>> [client.table(id=i) for i in m["rows"][0]["member_ids"]]      # doctest: +SKIP

        Raises :class:`InvalidInputError` for a bad request (checked here before anything is
        sent, with the server's limits) and :class:`ServerError` when the server cannot be
        reached, stays busy, refuses or fails."""
        body = {
            "family": {
                "reff_um": _grid(reff_um),
                "veff": _grid(veff),
                "interpolation_tolerance": float(interpolation_tolerance),
            },
            "wavelengths_nm": _grid(wavelengths_nm),
            "angles_deg": _grid(angles_deg),
            "index": _index(index),
            "temperature_c": _number(temperature_c),
            "medium_index": _number(medium_index),
            "tolerance": _number(tolerance),
            "precision": precision,
        }
        body = {k: val for k, val in body.items() if val is not None}
        return json.loads(_glory.get_family(json.dumps(body), self.url, progress))


class Picture(NamedTuple):
    """What :func:`render` returns."""

    linear: np.ndarray
    """(height, width, 3) float32: linear sRGB (D65 white), exposed, unclipped, from the top left."""
    srgb: np.ndarray
    """(height, width, 3) uint8 (``bits=8``) or uint16 (``bits=16``): clipped to [0, 1] and encoded
    with the sRGB transfer function (IEC 61966-2-1); ``srgb.tobytes()`` are the PNG's rows."""
    exposure_scale: float
    """The factor the exposure applied to radiance relative to the sunlight's white."""
    table: Table
    """The droplet table the picture was rendered with."""
    second_table: Optional[Table]
    """The second fog region's table (presets with two regions), else None."""
    sun_elevation_deg: float
    sun_azimuth_deg: float


def render(
    preset: str = "fog",
    *,
    sun_elevation_deg: Optional[float] = None,
    sun_azimuth_deg: Optional[float] = None,
    place: Optional[str] = None,
    local_time: Optional[str] = None,
    sun_spectrum: Optional[str] = None,
    distribution: Optional[str] = None,
    second_distribution: Optional[str] = None,
    visibility_m: Optional[float] = None,
    width: Optional[int] = None,
    height: Optional[int] = None,
    fov_deg: Optional[float] = None,
    wavelengths_nm: Optional[Grid] = None,
    tolerance: Optional[float] = None,
    exposure: Union[str, float] = "auto",
    bits: int = 8,
    tone: Optional[str] = None,
    white: Optional[str] = None,
    polariser_deg: Optional[float] = None,
    progress: Progress = None,
    server: Optional[str] = None,
    cache: Union[bool, str, os.PathLike] = True,
) -> Picture:
    """Render the glory and the observer's shadow on fog with the CPU reference renderer.

    Every keyword means what the flag of the same name of ``glory render`` means (and the query
    parameter of the server's ``GET /v1/render.png``): ``preset`` (``fog``, ``fog-dense``,
    ``fog-medium``, ``fog-thin``, ``emei-3pm``, ``emei-4pm``, ``emei-5pm``, ``aircraft``),
    the sun (``sun_elevation_deg``, ``sun_azimuth_deg``, or ``place="LAT,LON"`` with
    ``local_time="YYYY-MM-DDTHH:MM+HH:MM"`` by the NOAA solar-position algorithm;
    ``sun_spectrum`` ``"etr"`` or ``"blackbody"``), the droplets (``distribution``,
    ``visibility_m``), the camera (``width``, ``height``, ``fov_deg``), the table
    (``wavelengths_nm`` within 380–780, ``tolerance``; by default sized to the scene), the
    ``exposure`` (``"auto"`` or a factor), ``bits`` (8 or 16) and ``tone`` (``"compress"``, the
    default hue-preserving highlight compression, or ``"clip"``) of :attr:`Picture.srgb`, the
    ``white`` (``"sunlight"`` at the fog, the default, or ``"d65"`` daylight, which keeps a low
    sun's warmth), and ``polariser_deg``, a linear polariser's axis (0–180°, or ``None``).

    The light is single scattering in the fog slab (the phase function P11 of the table,
    blurred over the solar disk) plus a multiple-scattering term, the sun reddened by Rayleigh
    scattering (Bodhaine et al. 1999) and aerosols; spectra go to XYZ by the CIE 1931 observer
    and to linear sRGB. Tables come from the cache, ``server`` if given, else are built here.
    ``progress(fraction)`` follows the table and then the picture.
    """
    use_cache, cache_dir = _cache_dir(cache)
    wl = None if wavelengths_nm is None else (
        wavelengths_nm if isinstance(wavelengths_nm, str)
        else ",".join(repr(float(v)) for v in np.asarray(wavelengths_nm, dtype=float).reshape(-1))
    )
    exp = exposure if isinstance(exposure, str) else repr(float(exposure))
    if not 0 <= int(bits) <= 255:
        # The renderer's own words; a number this large is no u8 to hand it.
        raise InvalidInputError(f"bits: {int(bits)} is not a bit depth (allowed: 8, 16)")
    r = _glory.render_picture(
        preset, _number(sun_elevation_deg), _number(sun_azimuth_deg), place, local_time,
        sun_spectrum, distribution, second_distribution, _number(visibility_m),
        None if width is None else int(width), None if height is None else int(height),
        _number(fov_deg), wl, _number(tolerance), exp, int(bits), tone, white,
        None if polariser_deg is None else repr(float(polariser_deg)), progress, server,
        use_cache, cache_dir,
    )
    return Picture(*r)
