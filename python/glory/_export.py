"""Tables in the formats other codes read: the exports of ``glory lut export FILE --to FORMAT``
(the Rust crate glory-export, export/README.md and docs/exports.md), computed in Rust with the
GIL released. A file format is written to ``path`` byte for byte as the CLI writes it (or its
bytes returned); a data format is returned as Python data."""

from __future__ import annotations

import ast
import json
import os
from typing import Any, Sequence, Union

import numpy as np

from . import _glory

#: The formats, as ``glory lut export --to`` names them.
FORMATS = ("legendre", "libradtran", "mitsuba-xml", "mitsuba-dict", "exr", "exr-atlas")

_SETTINGS = ("streams", "moments", "moment_cutoff", "number_density_cm3", "unit_m",
             "phase_tolerance", "sun", "white", "angles_deg")


def _angles(v):
    if v is None or isinstance(v, str):
        return v
    return ",".join(repr(float(a)) for a in np.asarray(v, dtype=np.float64).reshape(-1))


def _legendre(data: bytes) -> dict:
    """The JSON of ``--to legendre`` with its numeric lists as float64 arrays."""
    e = json.loads(data)
    for k in ("wavelengths_nm", "cext_um2", "ssa", "g"):
        e[k] = np.asarray(e[k], dtype=np.float64)
    for w in e["wavelengths"]:
        for k in ("moments", "delta_m_moments"):
            w[k] = np.asarray(w[k], dtype=np.float64)
    return e


def _mitsuba_dict(text: str) -> dict:
    """The module ``--to mitsuba-dict`` writes (two literal assignments), read without running it:
    ``{"wavelengths_nm": [...], "media": {band: dict for mi.load_dict}}``."""
    out = {}
    for node in ast.parse(text).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            out[node.targets[0].id] = ast.literal_eval(node.value)
    return {"wavelengths_nm": out["WAVELENGTHS_NM"], "media": out["MEDIA"]}


def export(tables: Union[_glory.Table, Sequence[_glory.Table]], to: str,
           path: Union[str, os.PathLike, None] = None, **settings: Any) -> Any:
    """``tables`` (a :class:`Table`, or several for ``libradtran`` and ``exr-atlas``) in format
    ``to``, as ``glory lut export FILE… --to TO`` makes it; the keyword settings are that
    command's flags with ``_`` for ``-``:

    * ``"legendre"``: Legendre moments of P11 in DISORT's PMOM convention (χ₀ = 1, χ₁ = g) and
      δ-M for ``streams`` (default 16; f = χ_NSTR, Wiscombe 1977); ``moments`` (a fixed count) and
      ``moment_cutoff`` (1e-5). Returns the JSON's dict, its lists float64 arrays.
    * ``"libradtran"``: libRadtran's netCDF water-cloud property file (``wc_properties``), from
      tables on an equidistant r_eff grid; the Legendre settings as above.
    * ``"mitsuba-xml"``, ``"mitsuba-dict"``: a Mitsuba 3 ``homogeneous`` medium with a
      ``tabphase`` per wavelength; ``number_density_cm3`` (100), ``unit_m`` (1),
      ``phase_tolerance`` (1e-2). ``mitsuba-dict`` returns ``{"wavelengths_nm": [...], "media":
      {band: dict for mi.load_dict}}``; ``mitsuba-xml`` the XML as a ``str``.
    * ``"exr"``, ``"exr-atlas"``: linear-sRGB phase-function texture (an atlas over r_eff of
      several tables), 16-bit float OpenEXR; ``sun`` (``"etr"`` or ``"blackbody:T"``), ``white``
      (``"sun"`` or a spectrum), ``angles_deg`` (uniform: ``"START:STOP:COUNT"`` or a list).
      Returns the file's bytes.

    With ``path`` the file the CLI writes is written there instead (the same bytes) and ``None``
    returned. Bad settings raise :class:`InvalidInputError` with the CLI's message, the keyword
    named where the CLI names its flag."""
    unknown = sorted(set(settings) - set(_SETTINGS))
    if unknown:
        raise TypeError(f"export() got unexpected keyword argument(s) {', '.join(unknown)}; "
                        f"allowed {', '.join(_SETTINGS)}")
    if isinstance(tables, _glory.Table):
        tables = [tables]
    kw = dict(settings)
    if "angles_deg" in kw:
        kw["angles_deg"] = _angles(kw["angles_deg"])
    for k in ("moment_cutoff", "number_density_cm3", "unit_m", "phase_tolerance"):
        if k in kw:
            kw[k] = float(kw[k])
    out = None if path is None else os.fspath(path)
    data = _glory.export_tables(list(tables), str(to), out, **kw)
    if data is None:
        return None
    if to == "legendre":
        return _legendre(data)
    if to == "mitsuba-dict":
        return _mitsuba_dict(data.decode())
    if to == "mitsuba-xml":
        return data.decode()
    return data
