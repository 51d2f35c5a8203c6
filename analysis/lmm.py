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

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pandas as pd
from scipy import linalg, optimize, stats

from . import satterthwaite
from .threads import one_blas_thread
from .ordinal import check_columns, make_design

SINGULAR_THETA = 1e-4   # a relative SD below this is a boundary (singular) fit
THETA_STEP_SCALE = 1.0  # the derivatives' steps in a relative SD are at least 1 % of this


@dataclass
class _Cross:
    """Cross-products fixed across evaluations (see the module docstring)."""

    n: int
    p: int
    q2: int                      # levels of the kept factor (0 when only one factor)
    counts1: np.ndarray          # (q1,) observations per eliminated level
    blocks: list                 # [(count, W_c' W_c)] with W = [Z1'Z2, Z1'X, Z1'y] rows of that count
    n2: np.ndarray               # (q2,) observations per kept level
    R0: np.ndarray               # (m, m) cross-product of [Z2, X, y], m = q2 + p + 1


def _cross(y: np.ndarray, X: np.ndarray, g1: np.ndarray, q1: int, g2: np.ndarray | None, q2: int) -> _Cross:
    n, p = X.shape
    Z2 = np.zeros((n, q2))
    if q2:
        Z2[np.arange(n), g2] = 1.0
    A = np.hstack([Z2, X, y[:, None]])                 # (n, m)
    W = np.zeros((q1, A.shape[1]))
    np.add.at(W, g1, A)                                # Z1' A
    counts1 = np.bincount(g1, minlength=q1)
    blocks = [(c, W[counts1 == c].T @ W[counts1 == c]) for c in np.unique(counts1)]
    return _Cross(n, p, q2, counts1, blocks, Z2.sum(axis=0), A.T @ A)


def _factor(cr: _Cross, theta: np.ndarray) -> tuple[np.ndarray, float]:
    """Cholesky factor (lower) of the Schur complement of [Z2 Lambda2, X, y] after eliminating
    the first factor, and sum log(1 + theta_1^2 n_g) (the eliminated block's log-determinant)."""
    t1 = theta[0]
    t2 = theta[1] if cr.q2 else 0.0
    m = cr.R0.shape[0]
    scale = np.ones(m)
    scale[:cr.q2] = t2
    S = cr.R0 * np.outer(scale, scale)
    S[np.arange(cr.q2), np.arange(cr.q2)] += 1.0
    corr = np.zeros((m, m))
    for c, B in cr.blocks:
        corr += B / (1.0 + t1 * t1 * c)
    S -= t1 * t1 * corr * np.outer(scale, scale)
    logdet1 = float(np.log1p(t1 * t1 * cr.counts1).sum())
    return linalg.cholesky(S, lower=True, check_finite=False), logdet1


def _pieces(cr: _Cross, theta: np.ndarray):
    """(log|L|^2, log|R_X|^2, r^2, L) at theta."""
    L, logdet1 = _factor(cr, theta)
    d = np.diag(L)
    q2, p = cr.q2, cr.p
    logL = logdet1 + 2 * np.log(d[:q2]).sum()
    logRX = 2 * np.log(d[q2:q2 + p]).sum()
    return logL, logRX, d[-1] ** 2, L


def reml_deviance(cr: _Cross, theta: np.ndarray) -> float:
    """lme4's profiled REML criterion at theta (``REMLcrit`` at the optimum)."""
    try:
        logL, logRX, r2, _ = _pieces(cr, np.abs(theta))
    except linalg.LinAlgError:
        return np.inf
    dof = cr.n - cr.p
    return float(logL + logRX + dof * (1 + np.log(2 * np.pi * r2 / dof)))


def _deviance_full(cr: _Cross, varpar: np.ndarray) -> float:
    """The REML deviance at (theta, sigma), not profiled over sigma (lmerTest's devfun)."""
    theta, sigma = varpar[:-1], varpar[-1]
    logL, logRX, r2, _ = _pieces(cr, theta)
    return float(logL + logRX + r2 / sigma ** 2 + (cr.n - cr.p) * np.log(2 * np.pi * sigma ** 2))


def _beta_vcov(cr: _Cross, theta: np.ndarray, sigma: float | None = None):
    """(beta, vcov(beta) at sigma, sigma^2 REML estimate) at theta."""
    _, _, r2, L = _pieces(cr, theta)
    q2, p = cr.q2, cr.p
    RX = L[q2:q2 + p, q2:q2 + p]                       # lower: X-block of the factor
    rXy = L[-1, q2:q2 + p]
    beta = linalg.solve_triangular(RX.T, rXy, lower=False)
    inv = linalg.cho_solve((RX, True), np.eye(p))
    s2 = r2 / (cr.n - cr.p)
    return beta, (s2 if sigma is None else sigma ** 2) * inv, s2


def _polish(cr: _Cross, theta: np.ndarray, h: float = 1e-5) -> np.ndarray:
    """Newton steps on the profiled criterion (finite-difference derivatives) over the
    components off the boundary: L-BFGS-B on numerical gradients stops at ~1e-6 in theta, lme4's
    bobyqa at ~1e-7; these steps reach the optimum to ~1e-9."""
    theta = theta.copy()
    for _ in range(10):
        free = np.flatnonzero(theta > 1e-6)
        if not len(free):
            break
        f0 = reml_deviance(cr, theta)
        g, H = np.zeros(len(free)), np.zeros((len(free), len(free)))
        for a, i in enumerate(free):
            ei = np.zeros_like(theta)
            ei[i] = h
            fp, fm = reml_deviance(cr, theta + ei), reml_deviance(cr, theta - ei)
            g[a], H[a, a] = (fp - fm) / (2 * h), (fp - 2 * f0 + fm) / h ** 2
            for b in range(a):
                ej = np.zeros_like(theta)
                ej[free[b]] = h
                H[a, b] = H[b, a] = (reml_deviance(cr, theta + ei + ej) - reml_deviance(cr, theta + ei - ej)
                                     - reml_deviance(cr, theta - ei + ej) + reml_deviance(cr, theta - ei - ej)) / (4 * h * h)
        if np.any(np.linalg.eigvalsh(H) <= 0):
            break
        step = np.linalg.solve(H, g)
        cand = theta.copy()
        cand[free] = np.maximum(theta[free] - step, 0.0)
        if reml_deviance(cr, cand) > f0:
            break
        theta = cand
        if np.max(np.abs(step)) < 1e-9:
            break
    return theta


# Relative SDs tried along a zero component's own direction before a boundary optimum is accepted
BOUNDARY_PROBES = (1e-3, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0)


def _minimise(cr: _Cross, k: int) -> tuple[np.ndarray, int]:
    """The REML optimum over theta >= 0, and the number of criterion evaluations.

    The criterion depends on theta only through theta^2, so its gradient at theta_k = 0 is
    exactly 0: a gradient method that reaches the bound in theta cannot see that leaving it
    would lower the criterion. L-BFGS-B therefore runs on phi = theta^2 >= 0, where the
    derivative at 0 is the true one-sided slope; then Newton steps polish the free components,
    and each component at 0 is probed along its own direction (``BOUNDARY_PROBES``): if any
    probe lowers the criterion, the search restarts from there."""
    evals = 0

    def crit(phi):
        return reml_deviance(cr, np.sqrt(np.maximum(phi, 0.0)))

    def run(theta0):
        nonlocal evals
        res = optimize.minimize(crit, np.asarray(theta0) ** 2, method="L-BFGS-B", bounds=[(0, None)] * k,
                                options={"ftol": 1e-15, "gtol": 1e-11, "eps": 1e-9, "maxiter": 500})
        evals += int(res.nfev)
        return _polish(cr, np.sqrt(np.clip(res.x, 0, None)))

    best = None
    for start in (np.ones(k), np.full(k, 0.3)):        # lme4 starts at theta = 1
        theta = run(start)
        if best is None or reml_deviance(cr, theta) < reml_deviance(cr, best):
            best = theta
    for _ in range(k):                                 # each restart frees at least one component
        f0, moved = reml_deviance(cr, best), None
        for i in np.flatnonzero(best < 1e-6):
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
    best[best < 1e-7] = 0.0
    return best, evals


@dataclass
class LmmFit:
    """A fitted LMM: fixed effects, their covariance, variance components, REML criterion."""

    names: list[str]
    beta: np.ndarray
    vcov: np.ndarray
    theta: np.ndarray               # relative SDs (sigma_k / sigma), one per random factor
    sigma: float
    groups: list[str]
    n_levels: list[int]
    remlcrit: float
    n: int
    cross: _Cross
    order: list[int]                # the factors in the cross-product's order (larger first)
    info: dict
    design: object = None           # analysis.ordinal.Design of the fixed effects
    interaction: tuple | None = None

    @property
    def variances(self) -> dict[str, float]:
        out = {g: float((t * self.sigma) ** 2) for g, t in zip(self.groups, self.theta)}
        out["Residual"] = float(self.sigma ** 2)
        return out

    @property
    def singular(self) -> bool:
        return bool(np.any(self.theta < SINGULAR_THETA))

    @cached_property
    def _varpar_derivatives(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, dV): A = 2 H^+ of the unprofiled REML deviance in varpar = (theta, sigma), dV the
        (k, p, p) derivatives of vcov(beta) in varpar (lmerTest's ``vcov_varpar`` and
        ``Jac_list``), by Richardson-extrapolated central differences."""
        varpar = np.concatenate([self.theta[self.order], [self.sigma]])
        # steps: relative to sigma; for a relative SD at least THETA_STEP_SCALE, since near 0 the
        # criterion is flat in theta and steps relative to theta drown in rounding (issue 22)
        scale = np.append(np.maximum(np.abs(varpar[:-1]), THETA_STEP_SCALE), self.sigma)
        H = satterthwaite.hessian(lambda v: _deviance_full(self.cross, v), varpar, scale)
        dV = satterthwaite.jacobian(lambda v: _beta_vcov(self.cross, v[:-1], v[-1])[1], varpar, scale)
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
         levels: dict | None = None, interaction: tuple[str, str] | None = None) -> LmmFit:
    """Fit ``lmer(response ~ terms [+ a:b] + (1 | g1) + (1 | g2), REML = TRUE)``.

    ``terms`` are factor (or numeric) columns, treatment-coded with ``levels`` (first =
    reference); ``interaction`` adds the product columns of two factor terms (R's ``a * b``);
    ``groups`` one or two grouping columns, each a random intercept. Raises ``ValueError``
    naming what cannot be estimated (too few levels, no residual variance, rank deficiency).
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
    codes, n_levels = [], []
    for g in groups:
        c, u = pd.factorize(df[g].astype(str), sort=True)
        if len(u) < 2:
            raise ValueError(f"not estimable: {g!r} has {len(u)} level(s); a random intercept needs 2")
        codes.append(c)
        n_levels.append(len(u))
    order = sorted(range(len(groups)), key=lambda i: -n_levels[i])   # eliminate the larger
    g1 = codes[order[0]]
    g2 = codes[order[1]] if len(groups) == 2 else None
    cr = _cross(y, X, g1, n_levels[order[0]], g2, n_levels[order[1]] if g2 is not None else 0)
    k = len(groups)
    theta, evals = _minimise(cr, k)
    beta, vcov, s2 = _beta_vcov(cr, theta)
    if s2 <= 0:
        raise ValueError("not estimable: no residual variance")
    theta_out = np.empty(k)
    for pos, i in enumerate(order):
        theta_out[i] = theta[pos]
    return LmmFit(names, beta, vcov, theta_out, float(np.sqrt(s2)), list(groups), n_levels,
                  reml_deviance(cr, theta), len(y), cr, order, {"evaluations": evals}, design,
                  interaction)
