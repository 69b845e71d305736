"""``glory.mie``: the exact Lorenz–Mie solution for homogeneous spheres, vectorised over x."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _glory


class MieResult(NamedTuple):
    """What :func:`glory.mie` returns; each efficiency has the broadcast shape of ``x`` and ``m``,
    ``s1`` and ``s2`` that shape plus one axis of angles."""

    qext: np.ndarray
    """Extinction efficiency, (2/x²) Σ (2n+1) Re(aₙ + bₙ) (Bohren & Huffman eq. 4.62)."""
    qsca: np.ndarray
    """Scattering efficiency, (2/x²) Σ (2n+1)(|aₙ|² + |bₙ|²) (BH eq. 4.61)."""
    qabs: np.ndarray
    """Absorption efficiency, Qext − Qsca (0 for a real index)."""
    qback: np.ndarray
    """Backscatter efficiency, |Σ (2n+1)(−1)ⁿ (aₙ − bₙ)|² / x² = 4π (dC_sca/dΩ)(180°) / (πr²)."""
    g: np.ndarray
    """Asymmetry parameter ⟨cos θ⟩ (Wiscombe 1979, eq. 8)."""
    s1: np.ndarray
    """S1(θ) = Σ (2n+1)/(n(n+1)) (aₙπₙ + bₙτₙ) (BH eq. 4.74), complex, unnormalised."""
    s2: np.ndarray
    """S2(θ) = Σ (2n+1)/(n(n+1)) (aₙτₙ + bₙπₙ) (BH eq. 4.74), complex, unnormalised."""
    terms: np.ndarray
    """Number of terms of the series (Wiscombe 1980's count, extended until the terms vanish)."""


def mie(x, m, angles_deg=None) -> MieResult:
    """Lorenz–Mie scattering by homogeneous spheres: efficiencies, g, and the amplitudes S1, S2.

    Parameters
    ----------
    x : array_like of float
        Size parameters x = 2π r N / λ (r the radius, λ the vacuum wavelength, N the medium's
        real index), each in [1e-6, 1e5]. Any shape.
    m : complex or array_like of complex
        Refractive index relative to the medium, **m = n + iκ with κ ≥ 0 absorbing** (Bohren &
        Huffman's sign; miepython and Wiscombe's MIEV0 write n − iκ). Re m in [0.5, 10], Im m in
        [0, 10]. Broadcast against ``x``; spheres that share an index are computed together.
    angles_deg : array_like of float, optional
        Scattering angles θ in degrees, in [0, 180], for S1 and S2. Default: none.

    Returns
    -------
    MieResult
        ``qext, qsca, qabs, qback, g, terms`` of the broadcast shape of ``x`` and ``m``;
        ``s1, s2`` of that shape + ``(len(angles_deg),)``. S1, S2 are the dimensionless
        amplitude functions of Bohren & Huffman (eq. 4.74), unnormalised: Qext = 4 Re S(0°)/x²
        (the optical theorem, BH eq. 4.76) and dC_sca/dΩ = (|S1|² + |S2|²) / (2k²). They are the
        complex conjugates of miepython's ``S1_S2(..., norm='wiscombe')``.

    Notes
    -----
    The coefficients aₙ, bₙ (BH eq. 4.88) come from the logarithmic derivative Dₙ(mx) by downward
    recurrence started with Lentz's continued fraction (Wiscombe 1980), eight spheres at a time in
    vector lanes; the angular sums are taken for a batch of spheres at once against πₙ ± τₙ
    (BH eqs. 4.46–4.47) tabulated at the angles, as S1 ± S2 (Wiscombe's MIEV0). The spheres are
    sorted by x and shared among the CPU's cores; the GIL is released meanwhile.

    Raises
    ------
    InvalidInputError
        An x, m or angle outside its range or not finite (the message names it and its range).

    Examples
    --------
    >>> import glory
    >>> r = glory.mie([1.0, 10.0, 100.0], 1.33 + 1e-8j, angles_deg=[0, 90, 180])
    >>> r.qext.shape, r.s1.shape
    ((3,), (3, 3))
    >>> bool(abs(r.qext[1] - 4 * r.s1[1, 0].real / 10.0**2) < 1e-12)
    True
    """
    x = np.asarray(x, dtype=np.float64)
    m = np.asarray(m, dtype=np.complex128)
    angles = np.zeros(0) if angles_deg is None else np.asarray(angles_deg, dtype=np.float64)
    if angles.ndim > 1:
        from ._errors import InvalidInputError

        raise InvalidInputError(
            f"angles_deg: a list of angles is one-dimensional, got shape {angles.shape}"
        )
    angles = np.ascontiguousarray(angles.reshape(-1))
    shape = np.broadcast_shapes(x.shape, m.shape)
    xs = np.ascontiguousarray(np.broadcast_to(x, shape).reshape(-1))
    ms = np.broadcast_to(m, shape).reshape(-1)
    n, a = xs.size, angles.size
    # S1, S2 at no angle: compute at 0° (a closed form) and keep none of it.
    run_angles = angles if a else np.zeros(1)
    out = [np.empty(n) for _ in range(5)] + [np.empty(n, dtype=np.int64)]
    s1 = np.empty((n, a), dtype=np.complex128)
    s2 = np.empty((n, a), dtype=np.complex128)
    if m.ndim == 0 or n == 0:
        groups = [(complex(m.reshape(-1)[0]) if m.size else 0j, slice(None))]
    else:
        unique, inverse = np.unique(ms, return_inverse=True)
        groups = [(complex(u), inverse.reshape(-1) == k) for k, u in enumerate(unique)]
    for mu, sel in groups:
        if n == 0:
            break
        r = _glory.mie_batch(np.ascontiguousarray(xs[sel]), mu.real, mu.imag, run_angles)
        for k in range(6):
            out[k][sel] = r[k]
        s1[sel] = r[6][:, :a]
        s2[sel] = r[7][:, :a]

    def shaped(v, extra=()):
        return v.reshape(shape + extra)[()]

    qext, qsca, qabs, qback, g, terms = (shaped(v) for v in out)
    return MieResult(
        qext, qsca, qabs, qback, g, shaped(s1, (a,)), shaped(s2, (a,)), terms
    )
