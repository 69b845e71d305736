"""glory.mie against published reference values, against miepython on the same arrays, and
its array API: shapes, broadcasting, grouping by index, errors, the GIL."""

import json
import subprocess
import threading
import time

import miepython
import numpy as np
import pytest

import glory


def test_published_reference_values(shared):
    cases = json.loads((shared / "reference" / "mie_reference.json").read_text())["cases"]
    assert len(cases) >= 50
    for c in cases:
        m = complex(c["m_re"], c["m_im"])
        angles = np.asarray(c.get("angles_deg", []), dtype=float)
        r = glory.mie(c["x"], m, angles)
        back = c.get("tol_back")
        for name in ("qext", "qsca", "g", "qback"):
            if name not in c:
                continue
            tol = back if (name == "qback" and back) else c["tol_q"]
            got, want = float(getattr(r, name)), c[name]
            assert abs(got - want) <= tol * max(abs(want), 1e-300), (c["id"], name, got, want)
        for name in ("s1", "s2"):
            if name not in c:
                continue
            want = np.array([complex(*v) for v in c[name]])
            got = getattr(r, name)
            scale = np.max(np.abs(want))
            err = np.abs(got - want) / scale
            tol = np.full(len(want), c["tol_s"])
            if back:
                tol[angles == 180.0] = back
            assert np.all(err <= tol), (c["id"], name, float(err.max()))


def miepython_reference(x, m, angles_deg):
    """miepython on the same spheres: its index is n − iκ and its amplitudes with
    norm='wiscombe' the complex conjugates of Bohren & Huffman's."""
    mu = np.cos(np.radians(angles_deg))
    qext, qsca, qback, g = miepython.efficiencies_mx(np.conj(m), x)
    s1 = np.empty((len(x), len(mu)), complex)
    s2 = np.empty_like(s1)
    for i, xi in enumerate(x):
        a, b = miepython.S1_S2(np.conj(m), xi, mu, norm="wiscombe")
        s1[i], s2[i] = np.conj(a), np.conj(b)
    return qext, qsca, qback, g, s1, s2


@pytest.mark.parametrize("m", [1.33 + 0j, 1.33 + 1e-3j, 1.5 + 0.5j])
def test_matches_miepython_on_an_array(m):
    rng = np.random.default_rng(7)
    x = np.sort(rng.uniform(0.05, 300.0, 120))
    angles = np.concatenate([np.linspace(0, 180, 37), [179.9, 0.1]])
    r = glory.mie(x, m, angles)
    qext, qsca, qback, g, s1, s2 = miepython_reference(x, m, angles)
    np.testing.assert_allclose(r.qext, qext, rtol=1e-8)
    np.testing.assert_allclose(r.qsca, qsca, rtol=1e-8)
    # miepython stops the series at Wiscombe's count x + 4.05 x^⅓ + 2; glory keeps terms until
    # they vanish. Qback, a sum that cancels, moves by up to 2e-5 near resonances for that (at
    # x = 244.59, m = 1.33: 3.2601127 at 271 terms, 3.2601219 at 291 and at 331, glory's value).
    np.testing.assert_allclose(r.qback, qback, rtol=1e-4)
    np.testing.assert_allclose(r.g, g, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(r.qabs, r.qext - r.qsca, rtol=1e-9, atol=1e-15)
    for got, want in ((r.s1, s1), (r.s2, s2)):
        scale = np.max(np.abs(want), axis=1, keepdims=True)
        # The same truncation, at the backward angles: 2e-8 of max |S| at most.
        assert np.max(np.abs(got - want) / scale) < 1e-6


def test_shapes_broadcasting_and_groups_by_index():
    x = np.array([[0.5, 5.0, 50.0], [1.0, 10.0, 100.0]])
    m = np.array([1.33 + 1e-4j, 1.5 + 0j, 1.33 + 1e-4j])
    angles = [0.0, 45.0, 90.0, 180.0]
    r = glory.mie(x, m, angles)
    assert r.qext.shape == (2, 3) and r.terms.shape == (2, 3)
    assert r.s1.shape == (2, 3, 4) and r.s1.dtype == np.complex128
    for i in range(2):
        for j in range(3):
            one = glory.mie(x[i, j], m[j], angles)
            assert np.ndim(one.qext) == 0 and one.s1.shape == (4,)
            assert one.qext == r.qext[i, j] and one.g == r.g[i, j]
            np.testing.assert_array_equal(one.s2, r.s2[i, j])
    # The optical theorem, Qext = 4 Re S(0°) / x² (BH eq. 4.76), for every sphere.
    np.testing.assert_allclose(r.qext, 4 * r.s1[..., 0].real / x**2, rtol=1e-12)
    none = glory.mie([1.0, 2.0], 1.33)
    assert none.s1.shape == (2, 0) and none.qext.shape == (2,)
    empty = glory.mie(np.zeros(0), 1.33, angles)
    assert empty.qext.shape == (0,) and empty.s1.shape == (0, 4)
    # Unsorted input comes back in its own order.
    xs = np.array([80.0, 0.3, 12.0, 0.3, 400.0])
    shuffled = glory.mie(xs, 1.33, angles)
    for k, xk in enumerate(xs):
        assert shuffled.qsca[k] == glory.mie(xk, 1.33, angles).qsca


def cli_error(glory_cli, *args):
    p = subprocess.run([glory_cli, *args], capture_output=True, text=True)
    assert p.returncode == 2, p
    line = p.stderr.strip()
    assert line.startswith("glory: ") and "\n" not in line
    return line[len("glory: "):]


def test_bad_input_raises_the_cli_message(glory_cli):
    with pytest.raises(glory.InvalidInputError) as e:
        glory.mie(0.0, 1.33)
    assert isinstance(e.value, ValueError) and isinstance(e.value, glory.GloryError)
    assert str(e.value) == cli_error(glory_cli, "mie", "--x", "0", "--m", "1.33")
    with pytest.raises(glory.InvalidInputError) as e:
        glory.mie(1.0, 1.33 + 11j)
    assert str(e.value) == cli_error(glory_cli, "mie", "--x", "1", "--m", "1.33+11i")
    with pytest.raises(glory.InvalidInputError, match=r"\(x\[2\]\)$"):
        glory.mie([1.0, 2.0, np.nan], 1.33)
    with pytest.raises(glory.InvalidInputError):
        glory.mie(1.0, 1.33, [0.0, 190.0])
    with pytest.raises(glory.InvalidInputError, match="one-dimensional"):
        glory.mie(1.0, 1.33, [[0.0, 10.0]])


def test_the_gil_is_released_while_it_computes():
    """While one thread computes, another runs Python: the longest pause of the second thread's
    loop is a small part of the computation's time (with the GIL held it would be nearly all)."""
    x = np.linspace(100.0, 3000.0, 400)
    angles = np.linspace(0, 180, 721)
    span = {}

    def work():
        span["start"] = time.perf_counter()
        glory.mie(x, 1.33 + 1e-6j, angles)
        span["end"] = time.perf_counter()

    t = threading.Thread(target=work)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    inside = [v for v in ticks if span["start"] <= v <= span["end"]]
    duration = span["end"] - span["start"]
    assert duration > 0.05, "the computation must take long enough to see"
    gaps = np.diff([span["start"], *inside, span["end"]])
    assert gaps.max() < 0.5 * duration, (gaps.max(), duration)


def test_docstring_examples_run():
    import doctest

    import glory._mie

    failed, tried = doctest.testmod(glory._mie, raise_on_error=False)
    assert tried > 0 and failed == 0
