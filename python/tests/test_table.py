"""Tables from Python: built here, checked against glory.mie and miepython, read and written as
.glorylut files that the Rust reader (`glory lut inspect`) agrees with, the CLI's files read here,
errors with the CLI's messages."""

import math
import pickle
import subprocess
import json

import miepython
import numpy as np
import pytest

import glory

MONO = dict(
    distribution="mono:r_um=1",
    wavelengths_nm="450,550,650",
    angles_deg="0:180:13",
    index=1.33 + 1e-4j,
    tolerance=1e-4,
    precision="f64",
)


@pytest.fixture(scope="module")
def mono(tmp_path_factory):
    return glory.build_table(**MONO, cache=tmp_path_factory.mktemp("cache"))


def test_a_monodisperse_table_is_the_single_sphere(mono):
    """One radius: ⟨C⟩ = Q πr², P11 = 2π (|S1|² + |S2|²) / (k² C_sca) (normalised to 4π)."""
    assert mono.p11.shape == (3, 13) and mono.dolp.shape == (3, 13)
    assert mono.origin == "built" and mono.precision == "f64" and len(mono.id) == 64
    r = 1.0
    for i, wl in enumerate(mono.wavelengths_nm):
        k = 2 * math.pi / (wl * 1e-3)
        x = k * r
        one = glory.mie(x, 1.33 + 1e-4j, mono.angles_deg)
        area = math.pi * r**2
        np.testing.assert_allclose(mono.cext_um2[i], one.qext * area, rtol=1e-9)
        np.testing.assert_allclose(mono.csca_um2[i], one.qsca * area, rtol=1e-9)
        np.testing.assert_allclose(mono.g[i], one.g, rtol=1e-9)
        i1, i2 = np.abs(one.s1) ** 2, np.abs(one.s2) ** 2
        p11 = 2 * math.pi * (i1 + i2) / (k**2 * mono.csca_um2[i])
        np.testing.assert_allclose(mono.p11[i], p11, rtol=1e-9)
        np.testing.assert_allclose(mono.dolp[i], (i1 - i2) / (i1 + i2), rtol=1e-9, atol=1e-12)
        # and miepython, independently (its index n − iκ).
        qext, qsca, qback, g = miepython.efficiencies_mx(1.33 - 1e-4j, x)
        np.testing.assert_allclose(mono.cext_um2[i], qext * area, rtol=1e-8)
        np.testing.assert_allclose(mono.g[i], g, rtol=1e-8)
    assert mono.moments["reff_um"] == pytest.approx(1.0)


def test_a_polydisperse_table_keeps_its_promises(tmp_path):
    fractions = []
    t = glory.build_table(
        "gamma:reff_um=5,veff=0.1",
        np.array([500.0, 600.0]),
        np.linspace(150, 180, 31),
        "water",
        tolerance=1e-2,
        progress=fractions.append,
        cache=tmp_path,
    )
    assert t.error_estimate <= t.tolerance == 1e-2
    assert fractions and all(0 <= f <= 1 for f in fractions)
    assert fractions == sorted(fractions)
    # ∫ P11 dΩ = 4π holds on the full sphere; here the ratios must at least be positive and finite.
    assert np.all(np.isfinite(t.p11)) and np.all(t.p11 > 0)
    np.testing.assert_allclose(t.ssa, t.csca_um2 / t.cext_um2, rtol=1e-6)
    assert t.moments["reff_um"] == pytest.approx(5.0, rel=2e-2)
    assert t.id == glory.table_id(
        "gamma:reff_um=5,veff=0.1", [500.0, 600.0], np.linspace(150, 180, 31), tolerance=1e-2
    )
    # The same request again comes from the cache, the same table.
    again = glory.build_table(
        "gamma:reff_um=5,veff=0.1", [500, 600], "150:180:31", tolerance=1e-2, cache=tmp_path
    )
    assert again.origin == "cache" and again.id == t.id and again.to_bytes() == t.to_bytes()
    # An exception in the callback is raised once the build ends.
    def boom(f):
        raise KeyError("stop")

    with pytest.raises(KeyError):
        glory.build_table("gamma:reff_um=4,veff=0.1", [500.0], "170:180:3", tolerance=1e-2,
                          progress=boom, cache=False)


def inspect_json(glory_cli, path):
    p = subprocess.run([glory_cli, "lut", "inspect", "--json", str(path)], capture_output=True,
                       text=True, check=True)
    return json.loads(p.stdout)


def test_files_written_here_read_in_rust_and_back(mono, glory_cli, tmp_path):
    path = tmp_path / "mono.glorylut"
    mono.save(path)
    j = inspect_json(glory_cli, path)
    assert j["id"] == mono.id and j["key"] == mono.key
    for name in ("wavelengths_nm", "angles_deg", "cext_um2", "csca_um2", "cabs_um2", "ssa", "g",
                 "cback_um2_sr", "p11", "dolp"):
        np.testing.assert_array_equal(np.array(j[name]), getattr(mono, name), err_msg=name)
    assert j["moments"] == mono.moments and j["error_estimate"] == mono.error_estimate
    back = glory.open_table(path)
    assert back.origin == "file" and back.id == mono.id and back.to_bytes() == mono.to_bytes()
    np.testing.assert_array_equal(back.p11, mono.p11)
    copied = pickle.loads(pickle.dumps(mono))
    assert copied.id == mono.id and np.array_equal(copied.dolp, mono.dolp)


def test_files_the_cli_builds_read_here(glory_cli, tmp_path):
    out = tmp_path / "cli.glorylut"
    subprocess.run(
        [glory_cli, "lut", "build", "--distribution", "gamma:reff_um=3,veff=0.05",
         "--wavelengths-nm", "450,650", "--angles-deg", "160:180:11", "--tolerance", "1e-2",
         "--no-cache", "--out", str(out)],
        check=True, capture_output=True,
    )
    t = glory.open_table(out)
    here = glory.build_table("gamma:reff_um=3,veff=0.05", "450,650", "160:180:11",
                             tolerance=1e-2, cache=False)
    assert t.id == here.id
    j = inspect_json(glory_cli, out)
    np.testing.assert_array_equal(np.array(j["p11"]), t.p11)
    # The file is f32; a table built here has its file's values (narrowed), bit for bit.
    np.testing.assert_array_equal(t.cext_um2, here.cext_um2)
    assert t.to_bytes() == here.to_bytes() == out.read_bytes()


def cli_error(glory_cli, *args):
    p = subprocess.run([glory_cli, *args], capture_output=True, text=True)
    assert p.returncode == 2
    return p.stderr.strip()[len("glory: "):]


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        (dict(tolerance=2.0), ["--tolerance", "2"]),
        (dict(wavelengths_nm="500:400:3"), ["--wavelengths-nm", "500:400:3"]),
        (dict(distribution="gamma:reff_um=-1,veff=0.1"), ["--distribution", "gamma:reff_um=-1,veff=0.1"]),
        (dict(index="1.33-2i"), ["--index", "1.33-2i"]),
        (dict(precision="f16"), ["--precision", "f16"]),
    ],
)
def test_bad_requests_raise_the_cli_message(glory_cli, kwargs, flags, tmp_path):
    args = dict(distribution="mono:r_um=1", wavelengths_nm="500", angles_deg="170:180:3")
    args.update(kwargs)
    with pytest.raises(glory.InvalidInputError) as e:
        glory.build_table(**args, cache=False)
    cli = {"--distribution": "mono:r_um=1", "--wavelengths-nm": "500", "--angles-deg": "170:180:3"}
    cli.update(dict(zip(flags[::2], flags[1::2])))
    argv = ["lut", "build", "--no-cache", "--out", str(tmp_path / "x.glorylut")]
    for flag, value in cli.items():
        argv += [flag, value]
    want = cli_error(glory_cli, *argv)
    flag = flags[0]
    assert str(e.value) == want.replace(flag, flag[2:].replace("-", "_"), 1), want


def test_bad_files_raise(tmp_path, mono):
    with pytest.raises(FileNotFoundError):
        glory.open_table(tmp_path / "nothing.glorylut")
    bad = bytearray(mono.to_bytes())
    bad[len(bad) // 2] ^= 0xFF
    path = tmp_path / "bad.glorylut"
    path.write_bytes(bytes(bad))
    with pytest.raises(glory.TableFileError) as e:
        glory.open_table(path)
    assert str(path) in str(e.value) and isinstance(e.value, ValueError)
