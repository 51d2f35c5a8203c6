"""Satterthwaite's denominator degrees of freedom for a linear mixed model, as ``lmerTest``.

For a contrast L beta (one row), ``df = 2 (L V L')^2 / (g' A g)`` with V = vcov(beta) as a
function of the variance parameters varpar = (theta, sigma), g the gradient of L V L' in varpar
and A = 2 H^-1 (H the Hessian of the unprofiled REML deviance, its Moore-Penrose inverse over
the eigenvalues above 1e-8, as lmerTest). An F test of several rows (``contestMD``) decomposes
L V L' into eigenvectors, one df per eigenvector, and combines them as lmerTest's
``get_Fstat_ddf``.

The derivatives are central differences refined by Richardson extrapolation, as lmerTest's
numDeriv (``method = "Richardson"``). Hand-written: SciPy's ``scipy.differentiate`` adapts the
step per element and needs vectorised callables, statsmodels' ``approx_hess3`` is one central
difference (the old code's single 1e-4 step was swamped by rounding). The base step is 2 % of
each parameter's scale (the caller's; :class:`analysis.lmm.LmmFit` uses sigma for sigma and at
least 1 for a relative SD, since near 0 the criterion is flat in theta and steps relative to
theta drown in rounding), halved ``RICHARDSON_LEVELS - 1`` times: the error is O(h^6). Measured
on a fit with a relative SD of 0.019, the df move by 2e-7 relative between base steps 1 % and 2 %
(by 1.5 % with steps relative to theta).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

RICHARDSON_LEVELS = 3
BASE_STEP = 2e-2
EIGEN_TOL = 1e-8       # lmerTest: eigenvalues of the Hessian below this are left out of A


def _steps(x: np.ndarray, scale: np.ndarray | None) -> np.ndarray:
    return BASE_STEP * (np.where(np.abs(x) > 1e-6, np.abs(x), 1.0) if scale is None else np.asarray(scale))


def _extrapolate(table: list) -> np.ndarray:
    """Richardson extrapolation of estimates at steps h, h/2, h/4, ... of an O(h^2) method."""
    est = [np.asarray(t, dtype=float) for t in table]
    for m in range(1, len(est)):
        f = 4.0 ** m
        est = [(f * est[i + 1] - est[i]) / (f - 1) for i in range(len(est) - 1)]
    return est[0]


def hessian(f: Callable[[np.ndarray], float], x: np.ndarray, scale: np.ndarray | None = None,
            many: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """Hessian of a scalar function by extrapolated central differences; the base step of
    component i is ``BASE_STEP * scale[i]`` (default: its size, 1 at 0). ``many`` (optional)
    evaluates f at a batch of points (b, k) -> (b,): all the points are then passed at once."""
    x = np.asarray(x, dtype=float)
    k = len(x)
    pairs = [(i, j) for i in range(k) for j in range(i)]
    pts, where = [x], []
    for level in range(RICHARDSON_LEVELS):
        E = np.diag(_steps(x, scale) / 2 ** level)
        start = len(pts)
        pts += [x + E[i] for i in range(k)] + [x - E[i] for i in range(k)]
        pts += [x + s1 * E[i] + s2 * E[j] for i, j in pairs for s1, s2 in ((1, 1), (1, -1), (-1, 1), (-1, -1))]
        where.append((start, np.diag(E)))
    v = many(np.array(pts)) if many is not None else np.array([f(p) for p in pts])
    f0, table = v[0], []
    for start, h in where:
        fp, fm = v[start:start + k], v[start + k:start + 2 * k]
        H = np.diag((fp - 2 * f0 + fm) / h ** 2)
        c = v[start + 2 * k:start + 2 * k + 4 * len(pairs)].reshape(-1, 4)
        for (i, j), (pp, pm, mp, mm) in zip(pairs, c):
            H[i, j] = H[j, i] = (pp - pm - mp + mm) / (4 * h[i] * h[j])
        table.append(H)
    return _extrapolate(table)


def jacobian(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray,
             scale: np.ndarray | None = None, many: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """Derivatives of an array-valued function, (k, *shape), by extrapolated central
    differences. ``many`` (optional) evaluates f at a batch of points (b, k) -> (b, *shape)."""
    x = np.asarray(x, dtype=float)
    k = len(x)
    h = np.array([_steps(x, scale) / 2 ** level for level in range(RICHARDSON_LEVELS)])   # (levels, k)
    pts = [x + s * h[level, i] * np.eye(k)[i] for i in range(k) for level in range(RICHARDSON_LEVELS)
           for s in (1, -1)]
    v = many(np.array(pts)) if many is not None else np.array([np.asarray(f(p)) for p in pts])
    v = v.reshape(k, RICHARDSON_LEVELS, 2, *v.shape[1:])
    out = []
    for i in range(k):
        table = [(v[i, level, 0] - v[i, level, 1]) / (2 * h[level, i]) for level in range(RICHARDSON_LEVELS)]
        out.append(_extrapolate(table))
    return np.array(out)


def varpar_covariance(H: np.ndarray) -> np.ndarray:
    """A = 2 H^+ over the eigenvalues above ``EIGEN_TOL`` (lmerTest's ``vcov_varpar``)."""
    w, U = np.linalg.eigh(H)
    pos = w > EIGEN_TOL
    return 2 * (U[:, pos] / w[pos]) @ U[:, pos].T


def contest1d(row: np.ndarray, beta: np.ndarray, vcov: np.ndarray, dV: np.ndarray,
              A: np.ndarray) -> tuple[float, float, float]:
    """(estimate, SE, df) of ``row @ beta`` (lmerTest's ``contest1D``). ``dV``: (k, p, p)."""
    v = float(row @ vcov @ row)
    g = np.einsum("p,kpq,q->k", row, dV, row)
    return float(row @ beta), float(np.sqrt(v)), float(2 * v * v / (g @ A @ g))


def fstat_ddf(nu: np.ndarray) -> float:
    """lmerTest's ``get_Fstat_ddf``: one df from the df of each eigen-contrast."""
    nu = np.asarray(nu, dtype=float)
    if len(nu) == 1:
        return float(nu[0])
    if np.all(np.abs(np.diff(nu)) < 1e-8):
        return float(nu.mean())
    if np.any(nu <= 2):
        return 2.0
    E = float(np.sum(nu / (nu - 2)))
    return 2 * E / (E - len(nu))


def contest_md(L: np.ndarray, beta: np.ndarray, vcov: np.ndarray, dV: np.ndarray,
               A: np.ndarray) -> tuple[float, int, float]:
    """(F, numerator df, Satterthwaite denominator df) of H0: L beta = 0 (lmerTest's
    ``contestMD``)."""
    L = np.atleast_2d(L)
    VL = L @ vcov @ L.T
    d, P = np.linalg.eigh(VL)
    d, P = d[::-1], P[:, ::-1]                         # descending, as R's eigen
    pos = d > max(np.finfo(float).eps ** 0.5 * d[0], 0)
    q = int(pos.sum())
    PtL = (P.T @ L)[:q]
    t2 = (PtL @ beta) ** 2 / d[:q]
    nu = [2 * d[m] ** 2 / (g @ A @ g) for m in range(q)
          for g in [np.einsum("p,kpq,q->k", PtL[m], dV, PtL[m])]]
    return float(t2.sum() / q), q, fstat_ddf(np.array(nu))
