"""Exports from Python: each format of `glory lut export` is, for the same table and settings,
what the CLI writes — the same bytes for the files, the same data for the JSON moments and the
Mitsuba dict — and a bad setting raises the CLI's message."""

import ast
import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import glory

try:
    import OpenEXR
except ImportError:
    OpenEXR = None

AXES = dict(wavelengths_nm="450,550,650", angles_deg="0:180:181", tolerance=1e-3)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """Two full-sphere tables on an equidistant r_eff grid (2 and 3 µm), saved as files."""
    d = tmp_path_factory.mktemp("tables")
    out = []
    for reff in (2, 3):
        t = glory.build_table(f"gamma:reff_um={reff},veff=0.05", **AXES, cache=False)
        p = d / f"reff{reff}.glorylut"
        t.save(p)
        out.append((t, p))
    return out


def cli_export(glory_cli, files, to, out, *flags):
    argv = [glory_cli, "lut", "export", *map(str, files), "--to", to, "--out", str(out), *flags]
    p = subprocess.run(argv, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return out.read_bytes()


def exr_content(data: bytes, tmp_path):
    """An OpenEXR file decoded by the OpenEXR library: its header's attributes (as text) and its
    pixels. The `exr` crate writes the custom attributes and the tiles in an order that changes
    from run to run, so two writes of the same texture are compared decoded."""
    if OpenEXR is None:  # as conftest.missing: a skip, a failure under GLORY_REQUIRE_ALL=1
        why = "the Python package OpenEXR is missing: pip install -r scripts/requirements-test.txt"
        if os.environ.get("GLORY_REQUIRE_ALL") == "1":
            pytest.fail(f"{why} (GLORY_REQUIRE_ALL=1)")
        pytest.skip(why)
    path = tmp_path / f"decode{len(list(tmp_path.iterdir()))}.exr"
    path.write_bytes(data)
    with OpenEXR.File(str(path)) as f:
        header = {k: repr(v) for k, v in f.header().items()}
        pixels = {k: np.array(v.pixels) for k, v in f.channels().items()}
    return header, pixels


def same_file(to, got: bytes, want: bytes, tmp_path):
    if to.startswith("exr"):
        (hg, pg), (hw, pw) = exr_content(got, tmp_path), exr_content(want, tmp_path)
        assert hg == hw and "glory_table_ids" in hg and len(got) == len(want)
        assert pg.keys() == pw.keys() == {"RGB"}
        np.testing.assert_array_equal(pg["RGB"], pw["RGB"])
        assert pg["RGB"].dtype == np.float16 and np.isfinite(pg["RGB"]).all() and pg["RGB"].max() > 0
    else:
        assert got == want


# (format, Python settings, the same as CLI flags)
CASES = [
    ("legendre", {}, []),
    ("legendre", dict(streams=8, moment_cutoff=1e-4), ["--streams", "8", "--moment-cutoff", "1e-4"]),
    ("libradtran", dict(streams=8), ["--streams", "8"]),
    ("mitsuba-xml", dict(number_density_cm3=50, unit_m=0.01), ["--number-density-cm3", "50", "--unit-m", "0.01"]),
    ("mitsuba-dict", {}, []),
    ("exr", dict(sun="blackbody:5700", angles_deg="0:180:91"), ["--sun", "blackbody:5700", "--angles-deg", "0:180:91"]),
]


@pytest.mark.parametrize("to, settings, flags", CASES)
def test_a_file_written_here_is_the_cli_file(glory_cli, tables, tmp_path, to, settings, flags):
    t, p = tables[0]
    want = cli_export(glory_cli, [p], to, tmp_path / "cli.out", *flags)
    assert t.export(to, tmp_path / "py.out", **settings) is None
    same_file(to, (tmp_path / "py.out").read_bytes(), want, tmp_path)
    got = glory.export(t, to, **settings)
    if to == "legendre":
        j = json.loads(want)
        assert got["table_id"] == t.id and got["count"] == j["count"] and got["streams"] == j["streams"]
        np.testing.assert_array_equal(got["g"], j["g"])
        np.testing.assert_array_equal(got["ssa"], t.ssa)
        for w, wj in zip(got["wavelengths"], j["wavelengths"], strict=True):
            assert isinstance(w["moments"], np.ndarray) and w["moments"][0] == 1.0
            np.testing.assert_array_equal(w["moments"], wj["moments"])
            np.testing.assert_array_equal(w["delta_m_moments"], wj["delta_m_moments"])
            assert w["delta_m_f"] == wj["delta_m_f"] and len(w["delta_m_moments"]) == j["streams"]
    elif to == "mitsuba-dict":
        module = {}
        for node in ast.parse(want.decode()).body:
            module[node.targets[0].id] = ast.literal_eval(node.value)
        assert got == {"wavelengths_nm": module["WAVELENGTHS_NM"], "media": module["MEDIA"]}
        assert got["wavelengths_nm"] == [450.0, 550.0, 650.0] and len(got["media"]) == 3
        assert {m["phase"]["type"] for m in got["media"].values()} == {"tabphase"}
    elif to == "mitsuba-xml":
        assert got == want.decode() and got.startswith("<")
    else:
        same_file(to, got, want, tmp_path)
        assert got[:4] == (b"CDF\x02" if to == "libradtran" else b"\x76\x2f\x31\x01")


@pytest.mark.parametrize("to", ["libradtran", "exr-atlas"])
def test_several_tables_are_the_cli_file(glory_cli, tables, tmp_path, to):
    want = cli_export(glory_cli, [p for _, p in tables], to, tmp_path / "cli.out")
    same_file(to, glory.export([t for t, _ in tables], to), want, tmp_path)
    glory.export([t for t, _ in tables], to, path=str(tmp_path / "py.out"))
    same_file(to, (tmp_path / "py.out").read_bytes(), want, tmp_path)


def cli_error(glory_cli, *args):
    p = subprocess.run([glory_cli, *args], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    return p.stderr.strip()[len("glory: "):]


@pytest.mark.parametrize(
    "to, settings, flags",
    [
        ("nope", {}, []),
        ("legendre", dict(streams=7), ["--streams", "7"]),
        ("legendre", dict(streams=32, moments=4), ["--streams", "32", "--moments", "4"]),
        ("exr", dict(sun="blackbody:50"), ["--sun", "blackbody:50"]),
        ("exr", dict(white="moon"), ["--white", "moon"]),
        ("exr", dict(angles_deg="0,10,30"), ["--angles-deg", "0,10,30"]),
        ("mitsuba-xml", dict(number_density_cm3=-1), ["--number-density-cm3=-1"]),
    ],
)
def test_bad_settings_raise_the_cli_message(glory_cli, tables, tmp_path, to, settings, flags):
    t, p = tables[0]
    with pytest.raises(glory.InvalidInputError) as e:
        t.export(to, tmp_path / "py.out", **settings)
    want = cli_error(glory_cli, "lut", "export", str(p), "--to", to, "--out", str(tmp_path / "x"), *flags)
    for flag in ["--to", *(f.split("=")[0] for f in flags if f.startswith("--"))]:
        want = want.replace(flag + " ", flag[2:].replace("-", "_") + " ", 1)
    assert str(e.value) == want
    assert not (tmp_path / "py.out").exists()


def test_one_table_formats_refuse_several(tables):
    with pytest.raises(glory.InvalidInputError, match="takes one table, got 2"):
        glory.export([t for t, _ in tables], "legendre")


def test_an_unwritable_path_is_an_oserror(tables, tmp_path):
    with pytest.raises(FileNotFoundError):
        tables[0][0].export("legendre", tmp_path / "no" / "such" / "dir.json")


def test_the_gil_is_released_while_it_exports(tables):
    """While one thread exports, another runs Python: the longest pause of the second thread's
    loop is a small part of the export's time (with the GIL held it would be nearly all)."""
    t = tables[0][0]
    span = {}

    def work():
        span["start"] = time.perf_counter()
        glory.export(t, "mitsuba-xml", phase_tolerance=1e-4)
        span["end"] = time.perf_counter()

    th = threading.Thread(target=work)
    ticks = []
    th.start()
    while th.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    th.join()
    inside = [v for v in ticks if span["start"] <= v <= span["end"]]
    duration = span["end"] - span["start"]
    assert duration > 0.05, "the export must take long enough to see"
    gaps = np.diff([span["start"], *inside, span["end"]])
    assert gaps.max() < 0.5 * duration, (gaps.max(), duration)
