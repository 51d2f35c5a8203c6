"""Linear mixed models with crossed random intercepts, REML, as ``lme4::lmer``.

    rating ~ v_cond * a_cond + (1 | participant) + (1 | animation),  REML = TRUE

y = X beta + Z_1 b_1 + Z_2 b_2 + e, with b_k ~ N(0, sigma_k^2 I) and e ~ N(0, sigma^2 I).
As lme4, the REML criterion is profiled over beta and sigma and minimised over the relative
SDs theta_k = sigma_k / sigma (bounded at 0):

    d(theta) = log|L_theta|^2 + log|R_X|^2 + (n - p) (1 + log(2 pi r^2 / (n - p)))

where L_theta L_theta' = Lambda' Z'Z Lambda + I, R_X the Cholesky factor of the fixed effects'
Schur complement and r^2 the penalised residual sum of squares: the diagonal of one Cholesky
factor of the cross-product of [Z Lambda, X, y]. lme4 uses a sparse Cholesky; SciPy has none, so
the structure of two crossed intercepts is used instead: the factor with more levels (the
participants) has a diagonal block in Z'Z, which is eliminated in closed form (its Schur
complement), leaving a dense (levels of the other factor + p + 1)-square matrix. Grouping the
eliminated levels by their number of observations makes that Schur complement a sum of a
handful of fixed cross-products weighted by 1 / (1 + theta_1^2 n_g), so one evaluation costs a
few hundred-square Cholesky factorisations whatever the number of participants.

statsmodels' ``MixedLM`` fits crossed effects only as variance components within one all-
embracing group: dense n x n work per iteration, which at 2,000 participants x 18 trials
(36,000 rows) is out of reach of the speed target; hence this module.

Denominator degrees of freedom by **Satterthwaite's** method, as ``lmerTest``: for a contrast
L beta, ``df = 2 (L V L')^2 / (g' A g)`` with V = vcov(beta) as a function of the variance
parameters (theta, sigma), g its gradient and A = 2 H^-1 (H the Hessian of the unprofiled REML
deviance), both by central differences, as lmerTest does with numDeriv.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pandas as pd
from scipy import linalg, optimize, sparse

from . import satterthwaite
from .threads import one_blas_thread
from .ordinal import check_columns, make_design

SINGULAR_THETA = 1e-4   # a relative SD below this is a boundary (singular) fit
THETA_STEP_SCALE = 1.0  # the derivatives' steps in a relative SD are at least 1 % of this


@dataclass
class _Cross:
    """Cross-products fixed across evaluations (see the module docstring).

    Each factor's term has its columns (1: an intercept; more: an intercept and random slopes)
    and its relative covariance factor T (lower triangular; diagonal when uncorrelated): the
    eliminated factor's T1 is r1 x r1, the kept factor's T2 r2 x r2 (repeated over its q2
    levels in the dense block). The eliminated levels that share one Z_i'Z_i and are numerous
    enough to pay for it are ``grouped``: their sum of A_i' K A_i is one product with a fixed
    (r1 r1, m m) cross-product; the others are done level by level (``direct_*``)."""

    n: int
    p: int
    q2: int                      # levels of the kept factor (0 when only one factor)
    r1: int                      # columns of the eliminated factor's term
    r2: int                      # columns of the kept factor's term
    rows1: np.ndarray            # T1[rows1[i], cols1[i]] = theta[i], lme4's order (lower triangle by column)
    cols1: np.ndarray
    rows2: np.ndarray            # T2[rows2[i], cols2[i]] = theta[len(rows1) + i]
    cols2: np.ndarray
    grouped: list                # [(count, C (r1, r1), G (r1 r1, m m))]
    direct_C: np.ndarray         # (s, r1, r1) Z_i'Z_i of the other eliminated levels
    direct_A: np.ndarray         # (s, r1, m) Z_i'[Z2, X, y] of the other eliminated levels
    R0: np.ndarray               # (m, m) cross-product of [Z2, X, y], m = q2 r2 + p + 1

    @property
    def k2(self) -> int:
        """Columns of the kept factor's block."""
        return self.q2 * self.r2

    @property
    def bounded(self) -> np.ndarray:
        """Which parameters are bounded below by 0 (the diagonals of T1 and T2)."""
        return np.concatenate([self.rows1 == self.cols1, self.rows2 == self.cols2])

    @cached_property
    def G_all(self) -> np.ndarray:
        """The grouped cross-products stacked, (groups r1 r1, m m)."""
        return np.concatenate([g[2] for g in self.grouped])

    def factors(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(T1, T2) at theta."""
        n1 = len(self.rows1)
        T1 = np.zeros((self.r1, self.r1))
        T1[self.rows1, self.cols1] = theta[:n1]
        T2 = np.zeros((self.r2, self.r2))
        T2[self.rows2, self.cols2] = theta[n1:]
        return T1, T2


# Precomputed (r1 r1, m m) cross-products kept at most for this many groups of levels (10 MB each
# at r1 = 5, m = 225); the rest are done level by level
MAX_GROUPED = 16


def _term_positions(r: int, correlated: bool) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of T's parameters in lme4's order: the lower triangle column by column
    (``(1 + x | g)``), or the diagonal (``(1 + x || g)``, one term per column)."""
    if not correlated:
        return np.arange(r), np.arange(r)
    pos = [(i, j) for j in range(r) for i in range(j, r)]
    return np.array([i for i, _ in pos], dtype=int), np.array([j for _, j in pos], dtype=int)


def _indicators(Z: np.ndarray, g: np.ndarray, q: int) -> sparse.csr_matrix:
    """Z (n, r) spread over the levels g: a sparse (n, q r) matrix with Z[t, a] in column g[t] r + a."""
    n, r = Z.shape
    return sparse.csr_matrix((Z.ravel(), (np.repeat(np.arange(n), r), (g[:, None] * r + np.arange(r)).ravel())),
                             shape=(n, q * r))


def _cross(y: np.ndarray, X: np.ndarray, Z1: np.ndarray, g1: np.ndarray, q1: int,
           Z2: np.ndarray | None, g2: np.ndarray | None, q2: int,
           correlated1: bool = True, correlated2: bool = True) -> _Cross:
    """The cross-products of y, X and the two factors' terms: Z1 (n, r1) the eliminated
    factor's columns at its levels g1, Z2 (n, r2) the kept factor's at g2 (None: no second factor)."""
    n, p = X.shape
    r1 = Z1.shape[1]
    r2 = Z2.shape[1] if q2 else 0
    parts = [_indicators(Z2, g2, q2)] if q2 else []
    A = sparse.hstack(parts + [sparse.csr_matrix(np.hstack([X, y[:, None]]))], format="csr")   # (n, m)
    m = A.shape[1]
    Zs = _indicators(Z1, g1, q1)
    ZA = np.asarray((Zs.T @ A).todense()).reshape(q1, r1, m)                 # Z_i' A per level
    C = np.asarray(Zs.T @ Z1).reshape(q1, r1, r1)                            # Z_i' Z_i per level
    keys, inverse, counts = np.unique(C.reshape(q1, -1), axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    grouped = []
    big = [g for g in np.argsort(-counts) if counts[g] > r1][:MAX_GROUPED]
    for g in big:
        Ag = ZA[inverse == g]                                                # (k, r1, m)
        G = np.einsum("kam,kbn->abmn", Ag, Ag, optimize=True).reshape(r1 * r1, m * m)
        grouped.append((int(counts[g]), keys[g].reshape(r1, r1), np.ascontiguousarray(G)))
    direct = ~np.isin(inverse, big)
    rows1, cols1 = _term_positions(r1, correlated1)
    rows2, cols2 = _term_positions(r2, correlated2) if q2 else (np.zeros(0, int), np.zeros(0, int))
    return _Cross(n, p, q2, r1, r2, rows1, cols1, rows2, cols2, grouped, C[direct], ZA[direct],
                  np.asarray((A.T @ A).todense()))


def _scale_kept(cr: _Cross, M: np.ndarray, T2: np.ndarray) -> np.ndarray:
    """Lambda' M Lambda for a batch (b, m, m), Lambda = blockdiag(I_q2 (x) T2, I), T2 (b, r2, r2):
    T2 applied to each kept level's rows and columns."""
    k2, m = cr.k2, M.shape[-1]
    if not k2:
        return M
    if cr.r2 == 1:
        s = np.ones((len(M), m))
        s[:, :k2] = T2[:, 0, :1]
        return M * s[:, :, None] * s[:, None, :]
    b = len(M)
    top = M[:, :k2].reshape(b, cr.q2, cr.r2, m)
    M[:, :k2] = (np.swapaxes(T2, 1, 2)[:, None] @ top).reshape(b, k2, m)
    left = M[:, :, :k2].reshape(b, m, cr.q2, cr.r2)
    M[:, :, :k2] = (left @ T2[:, None]).reshape(b, m, k2)
    return M


# Points evaluated together (the direct levels' work is (batch, levels, r1, m))
BATCH = 64


def _factor_batch(cr: _Cross, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For a batch of theta (b, k): the Cholesky factors (lower, (b, m, m)) of the Schur
    complement of [Z2 Lambda2, X, y] after eliminating the first factor, and the eliminated
    blocks' log-determinants, sum_i log|T1'C_iT1 + I| (b,). Batched so that the criterion's
    finite differences cost one pass over the cross-products, not one per point. Raises
    ``LinAlgError`` where a factor does not exist."""
    b = len(thetas)
    n1 = len(cr.rows1)
    T = np.zeros((b, cr.r1, cr.r1))
    T[:, cr.rows1, cr.cols1] = thetas[:, :n1]
    T2 = np.zeros((b, cr.r2, cr.r2))
    T2[:, cr.rows2, cr.cols2] = thetas[:, n1:]
    Tt = np.swapaxes(T, 1, 2)
    m = cr.R0.shape[0]
    eye = np.eye(cr.r1)
    logdet1 = np.zeros(b)
    corr = np.zeros((b, m * m))
    if cr.grouped:
        counts = np.array([g[0] for g in cr.grouped], dtype=float)
        C = np.array([g[1] for g in cr.grouped])                            # (g, r1, r1)
        M = Tt[:, None] @ C[None] @ T[:, None] + eye                        # (b, g, r1, r1)
        Lm = np.linalg.cholesky(M)
        logdet1 += 2 * (np.log(np.diagonal(Lm, axis1=2, axis2=3)).sum(axis=2) @ counts)
        K = T[:, None] @ np.linalg.solve(M, Tt[:, None])                    # T M^-1 T' (b, g, r1, r1)
        corr += K.reshape(b, -1) @ cr.G_all
    if len(cr.direct_C):
        M = Tt[:, None] @ cr.direct_C[None] @ T[:, None] + eye             # (b, s, r1, r1)
        Lm = np.linalg.cholesky(M)
        logdet1 += 2 * np.log(np.diagonal(Lm, axis1=2, axis2=3)).sum(axis=(1, 2))
        # A_i' T M_i^-1 T' A_i = B_i' B_i with B_i = Lm_i^-1 T' A_i
        B = np.linalg.solve(Lm, Tt[:, None] @ cr.direct_A[None]).reshape(b, -1, m)
        corr += (np.swapaxes(B, 1, 2) @ B).reshape(b, m * m)
    S = _scale_kept(cr, cr.R0[None] - corr.reshape(b, m, m), T2)
    S[:, np.arange(cr.k2), np.arange(cr.k2)] += 1.0
    return np.linalg.cholesky(S), logdet1


def _factor(cr: _Cross, theta: np.ndarray) -> tuple[np.ndarray, float]:
    """Cholesky factor (lower) of the Schur complement at one theta, and the eliminated
    blocks' log-determinant (see ``_factor_batch``)."""
    L, logdet1 = _factor_batch(cr, np.asarray(theta, dtype=float)[None])
    return L[0], float(logdet1[0])


def _pieces(cr: _Cross, theta: np.ndarray):
    """(log|L|^2, log|R_X|^2, r^2, L) at theta."""
    L, logdet1 = _factor(cr, theta)
    d = np.diag(L)
    q2, p = cr.k2, cr.p
    logL = logdet1 + 2 * np.log(d[:q2]).sum()
    logRX = 2 * np.log(d[q2:q2 + p]).sum()
    return logL, logRX, d[-1] ** 2, L


def _criteria(cr: _Cross, thetas: np.ndarray) -> np.ndarray:
    """lme4's profiled REML criterion at each theta of a batch (b, k); inf where the
    factorisation fails."""
    thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
    out = np.empty(len(thetas))
    dof = cr.n - cr.p
    # at most ~4e6 numbers of work arrays per chunk (the direct levels' (b, s, r1, m))
    size = max(1, min(BATCH, int(4e6 // (len(cr.direct_C) * cr.r1 * cr.R0.shape[0] + cr.R0.size))))
    for start in range(0, len(thetas), size):
        chunk = thetas[start:start + size]
        try:
            L, logdet1 = _factor_batch(cr, chunk)
        except np.linalg.LinAlgError:
            out[start:start + len(chunk)] = [reml_deviance(cr, t) for t in chunk] if len(chunk) > 1 else np.inf
            continue
        d = np.diagonal(L, axis1=1, axis2=2)
        q2, p = cr.k2, cr.p
        logL = logdet1 + 2 * np.log(d[:, :q2]).sum(axis=1)
        logRX = 2 * np.log(d[:, q2:q2 + p]).sum(axis=1)
        out[start:start + len(chunk)] = logL + logRX + dof * (1 + np.log(2 * np.pi * d[:, -1] ** 2 / dof))
    return out


def reml_deviance(cr: _Cross, theta: np.ndarray) -> float:
    """lme4's profiled REML criterion at theta (``REMLcrit`` at the optimum)."""
    return float(_criteria(cr, np.asarray(theta, dtype=float)[None])[0])


def _derivatives(cr: _Cross, theta: np.ndarray, free: np.ndarray, h: float) -> tuple[float, np.ndarray, np.ndarray]:
    """(criterion, gradient, Hessian) over the ``free`` components by central differences,
    all points in one batch."""
    k, f = len(theta), len(free)
    E = np.zeros((f, k))
    E[np.arange(f), free] = h
    pts = [theta[None], theta + E, theta - E]
    pairs = [(a, b) for a in range(f) for b in range(a)]
    if pairs:
        ia, ib = np.array(pairs).T
        pts += [theta + E[ia] + E[ib], theta + E[ia] - E[ib], theta - E[ia] + E[ib], theta - E[ia] - E[ib]]
    v = _criteria(cr, np.vstack(pts))
    f0, fp, fm = v[0], v[1:1 + f], v[1 + f:1 + 2 * f]
    g = (fp - fm) / (2 * h)
    H = np.diag((fp - 2 * f0 + fm) / h ** 2)
    if pairs:
        q = len(pairs)
        c = v[1 + 2 * f:].reshape(4, q)
        H[ia, ib] = H[ib, ia] = (c[0] - c[1] - c[2] + c[3]) / (4 * h * h)
    return float(f0), g, H


def _polish(cr: _Cross, theta: np.ndarray, h: float = 1e-5) -> tuple[np.ndarray, int]:
    """Newton steps on the profiled criterion (finite-difference derivatives) over the
    components off the boundary, and the criterion evaluations they took: L-BFGS-B on
    numerical gradients stops at ~1e-6 in theta, lme4's bobyqa at ~1e-7; these steps reach the
    optimum to ~1e-9. A step that does not lower the criterion is halved (up to 10 times)
    before the polish stops."""
    theta = theta.copy()
    bounded = cr.bounded
    evals = 0
    for _ in range(10):
        free = np.flatnonzero(~bounded | (theta > 1e-6))
        if not len(free):
            break
        f0, g, H = _derivatives(cr, theta, free, h)
        evals += 1 + 2 * len(free) ** 2
        if not np.all(np.isfinite(H)) or np.any(np.linalg.eigvalsh(H) <= 0):
            break
        step = np.linalg.solve(H, g)
        lower = np.where(bounded[free], 0.0, -np.inf)
        for _ in range(10):
            cand = theta.copy()
            cand[free] = np.maximum(theta[free] - step, lower)
            evals += 1
            if reml_deviance(cr, cand) <= f0:
                break
            step = step / 2
        else:
            break
        theta = cand
        if np.max(np.abs(step)) < 1e-9:
            break
    return theta, evals


# Relative SDs tried along a zero component's own direction before a boundary optimum is accepted
BOUNDARY_PROBES = (1e-3, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0)
# Finite-difference steps of the criterion (about 1e3): central in theta (it is smooth in every
# element of T, across 0 too), forward in phi = theta^2 (bounded at 0)
GRADIENT_STEP = 1e-6
PHI_STEP = 1e-9
SINGULAR_RESTART = 0.2  # a second start, T = 0.2 I, where correlated slopes end singular


def _start(cr: _Cross) -> np.ndarray:
    """lme4's start: T = I (diagonal 1, off-diagonal 0), the kept intercept's theta 1."""
    return cr.bounded.astype(float)


def _minimise(cr: _Cross) -> tuple[np.ndarray, int]:
    """The REML optimum over theta (T's diagonal >= 0), and the number of criterion evaluations.

    Without off-diagonal parameters (intercepts, or uncorrelated slopes) the criterion depends
    on each theta only through theta^2, so its gradient at theta_k = 0 is exactly 0: a gradient
    method that reaches the bound in theta cannot see that leaving it would lower the criterion.
    L-BFGS-B therefore runs on phi = theta^2 >= 0, where the derivative at 0 is the true
    one-sided slope. With correlated slopes it runs on theta itself (a column of T below a zero
    diagonal still moves the criterion) with central-difference gradients. Then Newton steps
    polish the free components, and each component at 0 is probed along its own direction
    (``BOUNDARY_PROBES``): if any probe lowers the criterion, the search restarts from there."""
    evals = 0
    bounded = cr.bounded
    squared = bool(bounded.all())
    k = len(bounded)

    def run(theta0):
        nonlocal evals
        if squared:
            def fun(phi):       # the criterion and its forward-difference gradient in phi, one batch
                pts = np.sqrt(np.maximum(np.vstack([phi, phi + PHI_STEP * np.eye(k)]), 0.0))
                v = _criteria(cr, pts)
                return v[0], (v[1:] - v[0]) / PHI_STEP
            res = optimize.minimize(fun, np.asarray(theta0) ** 2, jac=True, method="L-BFGS-B",
                                    bounds=[(0, None)] * k,
                                    options={"ftol": 1e-15, "gtol": 1e-11, "maxiter": 500})
            evals += int(res.nfev) * (k + 1)
            theta = np.sqrt(np.clip(res.x, 0, None))
        else:
            def fun(t):         # the criterion and its central-difference gradient, one batch
                E = GRADIENT_STEP * np.eye(k)
                v = _criteria(cr, np.vstack([t, t + E, t - E]))
                return v[0], (v[1:k + 1] - v[k + 1:]) / (2 * GRADIENT_STEP)
            res = optimize.minimize(fun, np.asarray(theta0, dtype=float), jac=True, method="L-BFGS-B",
                                    bounds=[(0, None) if b else (None, None) for b in bounded],
                                    options={"ftol": 1e-15, "gtol": 1e-9, "maxiter": 1000})
            evals += int(res.nfev) * (2 * k + 1)
            theta = res.x
        theta, n_polish = _polish(cr, theta)
        evals += n_polish
        return theta

    starts = [_start(cr)] + ([np.where(bounded, 0.3, 0.0)] if squared else [])   # lme4 starts at T = I
    best = None
    for start in starts:
        theta = run(start)
        if best is None or reml_deviance(cr, theta) < reml_deviance(cr, best):
            best = theta
    if not squared and np.any(bounded & (best < 1e-6)):
        # a singular correlated fit can be a local optimum: from T = I the search stopped 0.043
        # above lme4's criterion in s106_n12_unbalanced (valence), from T = 0.2 I it reached it
        theta = run(SINGULAR_RESTART * _start(cr))
        if reml_deviance(cr, theta) < reml_deviance(cr, best):
            best = theta
    for _ in range(int(bounded.sum())):                # each restart frees at least one component
        f0, moved = reml_deviance(cr, best), None
        for i in np.flatnonzero(bounded & (best < 1e-6)):
            for t in BOUNDARY_PROBES:
                probe = best.copy()
                probe[i] = t
                evals += 1
                if reml_deviance(cr, probe) < f0 - 1e-12:
                    moved = probe
                    break
            if moved is not None:
                break
        if moved is None:
            break
        theta = run(moved)
        if reml_deviance(cr, theta) < f0:
            best = theta
        else:
            break
    best[bounded & (best < 1e-7)] = 0.0
    return best, evals


def _deviance_full(cr: _Cross, varpar: np.ndarray) -> float:
    """The REML deviance at (theta, sigma), not profiled over sigma (lmerTest's devfun)."""
    theta, sigma = varpar[:-1], varpar[-1]
    logL, logRX, r2, _ = _pieces(cr, theta)
    return float(logL + logRX + r2 / sigma ** 2 + (cr.n - cr.p) * np.log(2 * np.pi * sigma ** 2))


def _full_batch(cr: _Cross, varpars: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For a batch of varpar = (theta, sigma) (b, k + 1): the unprofiled REML deviance (b,)
    and vcov(beta) at sigma (b, p, p), as lmerTest's devfun and vcov (``_deviance_full`` and
    ``_beta_vcov``, batched for the Satterthwaite derivatives)."""
    varpars = np.atleast_2d(varpars)
    p, q2 = cr.p, cr.k2
    dev, vcov = np.empty(len(varpars)), np.empty((len(varpars), p, p))
    size = max(1, min(BATCH, int(4e6 // (len(cr.direct_C) * cr.r1 * cr.R0.shape[0] + cr.R0.size))))
    for start in range(0, len(varpars), size):
        chunk = varpars[start:start + size]
        L, logdet1 = _factor_batch(cr, chunk[:, :-1])
        sigma = chunk[:, -1]
        d = np.diagonal(L, axis1=1, axis2=2)
        logL = logdet1 + 2 * np.log(d[:, :q2]).sum(axis=1)
        logRX = 2 * np.log(d[:, q2:q2 + p]).sum(axis=1)
        dev[start:start + len(chunk)] = (logL + logRX + d[:, -1] ** 2 / sigma ** 2
                                         + (cr.n - cr.p) * np.log(2 * np.pi * sigma ** 2))
        RX = L[:, q2:q2 + p, q2:q2 + p]
        inv = np.linalg.inv(RX)                                     # (RX RX')^-1 = RX'^-1 RX^-1
        vcov[start:start + len(chunk)] = (sigma ** 2)[:, None, None] * (np.swapaxes(inv, 1, 2) @ inv)
    return dev, vcov


def _beta_vcov(cr: _Cross, theta: np.ndarray, sigma: float | None = None):
    """(beta, vcov(beta) at sigma, sigma^2 REML estimate) at theta."""
    _, _, r2, L = _pieces(cr, theta)
    q2, p = cr.k2, cr.p
    RX = L[q2:q2 + p, q2:q2 + p]                       # lower: X-block of the factor
    rXy = L[-1, q2:q2 + p]
    beta = linalg.solve_triangular(RX.T, rXy, lower=False)
    inv = linalg.cho_solve((RX, True), np.eye(p))
    s2 = r2 / (cr.n - cr.p)
    return beta, (s2 if sigma is None else sigma ** 2) * inv, s2


@dataclass
class LmmFit:
    """A fitted LMM: fixed effects, their covariance, variance components, REML criterion.

    ``params`` is lme4's theta in this fit's order: the eliminated factor's T (lower triangle by
    column, or its diagonal), then the kept factor's relative SD. ``re_columns`` are the columns
    of the eliminated factor's term ("(Intercept)" and any random slopes)."""

    names: list[str]
    beta: np.ndarray
    vcov: np.ndarray
    params: np.ndarray
    sigma: float
    groups: list[str]
    n_levels: list[int]
    remlcrit: float
    n: int
    cross: _Cross
    order: list[int]                # the factors in the cross-product's order (eliminated first)
    info: dict
    design: object = None           # analysis.ordinal.Design of the fixed effects
    interaction: tuple | None = None
    re_columns: list[str] = field(default_factory=lambda: ["(Intercept)"])
    correlated: bool = True

    @property
    def _slope_pos(self) -> int:
        """Position (in ``order``) of the first group, whose term has ``re_columns``."""
        return self.order.index(0)

    def _term(self, pos: int) -> tuple[str, np.ndarray, list[str]]:
        """(group, T, columns) of the factor at position ``pos`` of ``order``."""
        T = self.cross.factors(self.params)[pos]
        cols = self.re_columns if pos == self._slope_pos else ["(Intercept)"]
        return self.groups[self.order[pos]], T, cols

    @property
    def T(self) -> np.ndarray:
        """The first group's relative covariance factor (r, r): its Sigma = sigma^2 T T'."""
        return self._term(self._slope_pos)[1]

    @property
    def covariance(self) -> np.ndarray:
        """Covariance of the first group's random effects (r, r), in ``re_columns`` order."""
        return self.sigma ** 2 * self.T @ self.T.T

    @property
    def theta(self) -> np.ndarray:
        """Relative SD (random-intercept SD / sigma) of each factor, in ``groups`` order (of the
        intercept, for the factor with slopes)."""
        out = np.empty(len(self.groups))
        for pos in range(len(self.groups)):
            T = self._term(pos)[1]
            out[self.order[pos]] = np.sqrt((T @ T.T)[0, 0])
        return out

    @property
    def variances(self) -> dict[str, float]:
        """Each random effect's variance, keyed by group (intercepts) or "group column" (slopes),
        and "Residual"."""
        out: dict[str, float] = {}
        for pos in sorted(range(len(self.groups)), key=lambda q: self.order[q]):
            g, T, cols = self._term(pos)
            cov = self.sigma ** 2 * T @ T.T
            for c, name in enumerate(cols):
                out[g if name == "(Intercept)" else f"{g} {name}"] = float(cov[c, c])
        out["Residual"] = float(self.sigma ** 2)
        return out

    @property
    def correlations(self) -> list[tuple[str, str, float]]:
        """(column, column, correlation) of each pair of the first group's random effects, when
        correlated (NaN where a variance is 0)."""
        if not self.correlated:
            return []
        cov = self.covariance
        sd = np.sqrt(np.diag(cov))
        cols = self.re_columns
        with np.errstate(invalid="ignore", divide="ignore"):
            return [(cols[j], cols[i], float(cov[i, j] / (sd[i] * sd[j])))
                    for j in range(len(cols)) for i in range(j + 1, len(cols))]

    @property
    def zero_components(self) -> list[str]:
        """The random effects whose SD is at the boundary: a diagonal of T below
        ``SINGULAR_THETA``, as lme4's ``isSingular``; named as ``variances``."""
        out = []
        for pos in sorted(range(len(self.groups)), key=lambda q: self.order[q]):
            g, T, cols = self._term(pos)
            out += [g if name == "(Intercept)" else f"{g} {name}"
                    for c, name in enumerate(cols) if T[c, c] < SINGULAR_THETA]
        return out

    @property
    def singular(self) -> bool:
        return bool(self.zero_components)

    @cached_property
    def _varpar_derivatives(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, dV): A = 2 H^+ of the unprofiled REML deviance in varpar = (theta, sigma), dV the
        (k, p, p) derivatives of vcov(beta) in varpar (lmerTest's ``vcov_varpar`` and
        ``Jac_list``), by Richardson-extrapolated central differences."""
        varpar = np.concatenate([self.params, [self.sigma]])
        # steps: relative to sigma; for a theta at least THETA_STEP_SCALE, since near 0 the
        # criterion is flat in theta and steps relative to theta drown in rounding (issue 22)
        scale = np.append(np.maximum(np.abs(varpar[:-1]), THETA_STEP_SCALE), self.sigma)
        H = satterthwaite.hessian(lambda v: _deviance_full(self.cross, v), varpar, scale,
                                  many=lambda vs: _full_batch(self.cross, vs)[0])
        dV = satterthwaite.jacobian(lambda v: _beta_vcov(self.cross, v[:-1], v[-1])[1], varpar, scale,
                                    many=lambda vs: _full_batch(self.cross, vs)[1])
        return satterthwaite.varpar_covariance(H), dV

    def satterthwaite(self, L: np.ndarray) -> list[tuple[float, float, float]]:
        """(estimate, SE, Satterthwaite df) of each contrast L_r beta (L: (r, p), or one row)."""
        A, dV = self._varpar_derivatives
        return [satterthwaite.contest1d(row, self.beta, self.vcov, dV, A) for row in np.atleast_2d(L)]

    def f_test(self, L: np.ndarray) -> tuple[float, int, float]:
        """(F, numerator df, Satterthwaite denominator df) of H0: L beta = 0, as lmerTest's
        ``contestMD`` (``anova(m, type = 3)`` for the rows of one term)."""
        A, dV = self._varpar_derivatives
        return satterthwaite.contest_md(L, self.beta, self.vcov, dV, A)


def model_matrix(design, df: pd.DataFrame, interaction: tuple[str, str] | None) -> tuple[np.ndarray, list[str]]:
    """R's ``model.matrix(~ a * b)`` (treatment coding) of ``design`` on ``df``: intercept, main
    effects, then the products of the two factors' columns (a's levels varying fastest)."""
    X = design.matrix(df)
    names = list(design.columns)
    if interaction is not None:
        a, b = interaction
        ia = [i for i, t in enumerate(design.term_of) if t == a]
        ib = [i for i, t in enumerate(design.term_of) if t == b]
        X = np.hstack([X] + [X[:, [i]] * X[:, [j]] for j in ib for i in ia])
        names += [f"{design.columns[i]}:{design.columns[j]}" for j in ib for i in ia]
    return np.hstack([np.ones((len(df), 1)), X]), ["(Intercept)"] + names


@one_blas_thread
def lmer(df: pd.DataFrame, response: str, terms: list[str], groups: list[str], *,
         levels: dict | None = None, interaction: tuple[str, str] | None = None,
         slopes: list[str] | None = None, correlated: bool = True) -> LmmFit:
    """Fit ``lmer(response ~ terms [+ a:b] + (1 [+ slopes] | g1) + (1 | g2), REML = TRUE)``.

    ``terms`` are factor (or numeric) columns, treatment-coded with ``levels`` (first =
    reference); ``interaction`` adds the product columns of two factor terms (R's ``a * b``);
    ``groups`` one or two grouping columns, each a random intercept. ``slopes``: fixed-effect
    columns by R's name (e.g. "v_condneutral") that also vary by the first group, correlated
    with its intercept and each other (``(1 + v_cond + a_cond | participant)``) or, with
    ``correlated=False``, each its own term (``(1 + v_condneutral + ... || participant)`` on 0/1
    columns). Raises ``ValueError`` naming what cannot be estimated (too few levels or
    observations, no residual variance, rank deficiency).

    >>> from analysis.simulate import simulate_study
    >>> d = simulate_study(12, seed=3).ratings
    >>> fit = lmer(d, "valence", ["v_cond", "a_cond"], ["participant", "animation"],
    ...            interaction=("v_cond", "a_cond"), slopes=["v_condneutral", "a_condhigh"])
    >>> fit.re_columns
    ['(Intercept)', 'v_condneutral', 'a_condhigh']
    """
    cols = [response, *terms, *groups]
    check_columns(df, cols, "linear mixed model")
    if not 1 <= len(groups) <= 2:
        raise ValueError("linear mixed model: one or two random-intercept factors")
    y = df[response].to_numpy(dtype=float)
    if np.ptp(y) == 0:
        raise ValueError(f"not estimable: zero variance (every {response} rating is {y[0]:g})")
    design = make_design(df, terms, levels)
    X, names = model_matrix(design, df, interaction)
    if np.linalg.matrix_rank(X) < X.shape[1]:
        raise ValueError("not estimable: the fixed-effects design is rank deficient (an empty "
                         "cell of the design)")
    slopes = list(slopes or [])
    unknown = [s for s in slopes if s not in names[1:] or ":" in s]
    if unknown:
        raise ValueError(f"linear mixed model: random slope(s) {unknown} are not main-effect columns "
                         f"of the fixed effects ({', '.join(n for n in names[1:] if ':' not in n)})")
    codes, n_levels = [], []
    for g in groups:
        c, u = pd.factorize(df[g].astype(str), sort=True)
        if len(u) < 2:
            raise ValueError(f"not estimable: {g!r} has {len(u)} level(s); a random intercept needs 2")
        codes.append(c)
        n_levels.append(len(u))
    re_columns = ["(Intercept)", *slopes]
    Zs = X[:, [names.index(c) for c in re_columns]]
    one = np.ones((len(y), 1))
    if slopes and len(groups) == 2:
        # eliminate the factor whose dense remainder is larger: the first group's r columns per
        # level, or the second's one (the participants at 2,000, the animations at 12)
        order = [0, 1] if n_levels[0] * len(re_columns) >= n_levels[1] else [1, 0]
    else:
        order = sorted(range(len(groups)), key=lambda i: -n_levels[i])   # eliminate the larger
    # lme4's check.nobs.vs.nRE, per term: more observations than the term's random effects
    for g, q, r in zip(groups, n_levels, [len(re_columns), 1]):
        if len(y) <= q * r:
            raise ValueError(f"not estimable: {q * r} random effects of {g} for {len(y)} observations "
                             "(lme4 needs more observations than a term's random effects)")
    Z = {0: Zs, 1: one}
    corr = {0: bool(correlated), 1: True}
    i1 = order[0]
    i2 = order[1] if len(groups) == 2 else None
    cr = _cross(y, X, Z[i1], codes[i1], n_levels[i1],
                Z[i2] if i2 is not None else None, codes[i2] if i2 is not None else None,
                n_levels[i2] if i2 is not None else 0, correlated1=corr[i1],
                correlated2=corr[i2] if i2 is not None else True)
    params, evals = _minimise(cr)
    beta, vcov, s2 = _beta_vcov(cr, params)
    if s2 <= 0:
        raise ValueError("not estimable: no residual variance")
    return LmmFit(names, beta, vcov, params, float(np.sqrt(s2)), list(groups), n_levels,
                  reml_deviance(cr, params), len(y), cr, order, {"evaluations": evals}, design,
                  interaction, re_columns, bool(correlated and len(re_columns) > 1))
