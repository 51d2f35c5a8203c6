"""Cumulative link mixed models: ``ordinal::clmm(y ~ x + (1 | participant), link = "logit")``.

The model (clmm's parametrisation, a random intercept per group)::

    logit P(Y_gi <= j | x, b_g) = theta_j - x_gi' beta - b_g,    b_g ~ N(0, sigma^2)

fitted by maximum likelihood with the random intercept integrated out per group by adaptive
Gauss-Hermite quadrature (``nagq`` nodes around each group's conditional mode, scaled by the
curvature there); ``nagq = 1`` is the Laplace approximation, clmm's default.

No Python library fits these (statsmodels has no cumulative link mixed model; its
``BinomialBayesMixedGLM`` is variational Bayes and binary only), so it is written here on
NumPy/SciPy. Writing b = sigma v with v ~ N(0, 1), one group's log-likelihood is
``log int exp(h(v)) dv - log(2 pi) / 2`` with ``h(v) = sum_i log P_i(v) - v^2 / 2``. The modes are
found by vectorised Newton steps safeguarded by bisection (h is concave: the logistic cell
probabilities are log-concave in a common shift, so h' is monotone and each mode is bracketed), and the gradient of the quadrature approximation is analytic,
including how the mode and the curvature move with the parameters (implicit differentiation:
``dv^/dphi = -h'_phi / h''``), which is what makes 2,000 participants fast. SEs come from the
Hessian of the log-likelihood by central differences of that gradient (clmm also
differentiates numerically); the SEs of thresholds and coefficients do not depend on how
sigma is parametrised (log sigma here) because the gradient is zero at the optimum.
EMMs and Tukey contrasts are those of emmeans for clmm: the latent scale, the (theta, beta)
block of the covariance (:func:`analysis.ordinal.emmeans_table`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import optimize, sparse, special, stats

from .threads import one_blas_thread
from .ordinal import (BOUNDARY, Design, OrdinalFitError, _fmt, _response_codes, check_columns, clm,
                      emmeans_table, make_design, threshold_names)

SINGULAR_SD = 1e-4   # a random-intercept SD below this (logit units) is a singular fit


def _logistic(u: np.ndarray, l: np.ndarray):
    """Cell probability P = F(u) - F(l), accurate in both tails, and the logistic density f
    with its first two derivatives at u and at l (0 at +-inf): (P, (f, f', f'') at u, at l)."""
    Fu, Fl = special.expit(u), special.expit(l)
    Su, Sl = special.expit(-u), special.expit(-l)          # 1 - F, without cancellation
    P = np.where(l > 0, Sl - Su, Fu - Fl)
    fu, fl = Fu * Su, Fl * Sl
    return P, (fu, fu * (Su - Fu), fu * (1 - 6 * Fu * Su)), (fl, fl * (Sl - Fl), fl * (1 - 6 * Fl * Sl))


@dataclass
class _Data:
    """The model's data, fixed across likelihood evaluations."""

    y: np.ndarray          # (n,) response codes 0..J-1
    X: np.ndarray          # (n, p) treatment-coded fixed effects
    group: np.ndarray      # (n,) group codes 0..G-1
    n_groups: int
    n_cuts: int
    S: sparse.csr_matrix   # (G, n) group indicator: S @ v sums rows by group
    T_up: np.ndarray       # (n, J-1) one-hot of the row's upper threshold (none for the top)
    T_lo: np.ndarray       # (n, J-1) one-hot of the row's lower threshold (none for the bottom)


class _Likelihood:
    """The (negative) log-likelihood and its gradient in psi = (theta, beta, log sigma), with
    the conditional modes kept between calls as warm starts."""

    def __init__(self, data: _Data, nagq: int):
        if nagq < 1:
            raise ValueError(f"nAGQ must be a positive integer (1 = Laplace), got {nagq}")
        self.d, self.nagq = data, int(nagq)
        z, w = special.roots_hermite(self.nagq)          # for int exp(-z^2) g(z) dz
        self.z, self.logw = z, np.log(w) + z * z
        self.mode = np.zeros(data.n_groups)

    def _rows(self, psi: np.ndarray, v_rows: np.ndarray, order: int):
        """Per-row quantities at the (per-row) random effect values ``v_rows``."""
        d = self.d
        theta, beta, sigma = psi[:d.n_cuts], psi[d.n_cuts:-1], np.exp(psi[-1])
        lin = d.X @ beta
        top, bottom = d.y == d.n_cuts, d.y == 0
        up = np.where(top, np.inf, theta[np.minimum(d.y, d.n_cuts - 1)] - lin)
        lo = np.where(bottom, -np.inf, theta[np.maximum(d.y - 1, 0)] - lin)
        shift = sigma * v_rows
        if v_rows.ndim == 2:                               # (n, K): rows at every node
            up, lo = up[:, None], lo[:, None]
        u, l = up - shift, lo - shift
        P, (fu, f1u, f2u), (fl, f1l, f2l) = _logistic(u, l)
        P1, P2 = fu - fl, f1u - f1l
        G1 = P1 / P
        G2 = P2 / P - G1 * G1
        out = {"logP": np.log(P), "G1": G1, "G2": G2, "fu": fu / P, "fl": fl / P}
        if order >= 3:
            P3 = f2u - f2l
            out["G3"] = P3 / P - 3 * P2 * P1 / (P * P) + 2 * G1 ** 3
            du1 = f1u / P - G1 * fu / P
            dl1 = -f1l / P + G1 * fl / P
            out["du1"], out["dl1"] = du1, dl1
            out["du2"] = f2u / P - (P2 / P) * fu / P - 2 * G1 * du1
            out["dl2"] = -f2l / P + (P2 / P) * fl / P - 2 * G1 * dl1
        return out, sigma

    def _modes(self, psi: np.ndarray) -> np.ndarray:
        """Each group's conditional mode of h, by Newton steps safeguarded by bisection.

        h'(v) = -sigma sum_i G1_i(sigma v) - v is strictly decreasing (h is concave) and, as
        |G1| <= 1 for the logit link, positive at v = -(sigma n_g + 1) and negative at
        sigma n_g + 1: each group's root lies in that bracket. A Newton step that leaves the
        current bracket is replaced by its midpoint, and the bracket shrinks at every step, so
        the iteration cannot cycle (undamped Newton steps did, issue 22). Hand-written:
        ``scipy.optimize`` brackets one scalar root at a time, and there is one per group."""
        d = self.d
        sigma = np.exp(psi[-1])
        width = sigma * np.bincount(d.group, minlength=d.n_groups) + 1.0
        lo, hi = -width, width.copy()
        v = np.clip(self.mode, lo, hi)
        for _ in range(200):
            r, _ = self._rows(psi, v[d.group], order=2)
            h1 = -sigma * (d.S @ r["G1"]) - v
            h2 = sigma * sigma * (d.S @ r["G2"]) - 1.0
            lo = np.where(h1 > 0, v, lo)
            hi = np.where(h1 < 0, v, hi)
            cand = v - h1 / h2
            inside = (cand > lo) & (cand < hi)
            new = np.where(inside, cand, 0.5 * (lo + hi))
            new = np.where(h1 == 0, v, new)
            step = np.abs(new - v)
            v = new
            if np.max(step) < 1e-11 or np.max(hi - lo) < 1e-11:
                break
        else:
            raise OrdinalFitError("the conditional modes of the random effects did not converge")
        self.mode = v
        return v

    def value_grad(self, psi: np.ndarray, grad: bool = True):
        """(-loglik, -gradient) at psi; +inf when a cell probability is zero."""
        d = self.d
        with np.errstate(all="ignore"):
            if not np.all(np.isfinite(psi)) or np.any(np.diff(psi[:d.n_cuts]) <= 0):
                return (np.inf, np.zeros_like(psi)) if grad else np.inf
            vhat = self._modes(psi)
            r, sigma = self._rows(psi, vhat[d.group], order=3)
            sumG1, sumG2, sumG3 = d.S @ r["G1"], d.S @ r["G2"], d.S @ r["G3"]
            h2 = sigma ** 2 * sumG2 - 1.0                  # (G,) < 0
            h3 = -sigma ** 3 * sumG3
            s = 1.0 / np.sqrt(-h2)                         # (G,) scale of the quadrature
            nodes = vhat[:, None] + np.sqrt(2.0) * s[:, None] * self.z[None, :]   # (G, K)
            rk, _ = self._rows(psi, nodes[d.group], order=1)
            hk = (d.S @ rk["logP"]) - 0.5 * nodes ** 2     # (G, K)
            a = self.logw[None, :] + hk
            lse = special.logsumexp(a, axis=1)
            ll_g = np.log(np.sqrt(2.0) * s) + lse - 0.5 * np.log(2 * np.pi)
            ll = float(ll_g.sum())
            if not np.isfinite(ll):
                return (np.inf, np.zeros_like(psi)) if grad else np.inf
            if not grad:
                return -ll
            # partial derivatives at the mode, per group: of h' and h'' w.r.t. (theta, beta, sigma)
            X, Tu, Tl = d.X, d.T_up, d.T_lo
            dh1 = np.hstack([-sigma * (d.S @ (Tu * r["du1"][:, None] + Tl * r["dl1"][:, None])),
                             sigma * (d.S @ (X * r["G2"][:, None])),
                             (-sumG1 + sigma * vhat * sumG2)[:, None]])
            dh2 = np.hstack([sigma ** 2 * (d.S @ (Tu * r["du2"][:, None] + Tl * r["dl2"][:, None])),
                             -sigma ** 2 * (d.S @ (X * r["G3"][:, None])),
                             (2 * sigma * sumG2 - sigma ** 2 * vhat * sumG3)[:, None]])
            dv = -dh1 / h2[:, None]                        # (G, P) d mode / d phi
            ds = 0.5 * s[:, None] ** 3 * (dh2 + h3[:, None] * dv)
            pi = np.exp(a - lse[:, None])                  # (G, K) normalised node weights
            g = ds / s[:, None]
            K = self.nagq
            for k in range(K):
                vk = nodes[:, k]
                rk_k = {key: val[:, k] for key, val in rk.items()}
                dh_theta = d.S @ (Tu * rk_k["fu"][:, None] - Tl * rk_k["fl"][:, None])
                dh_beta = -(d.S @ (X * rk_k["G1"][:, None]))
                sG1 = d.S @ rk_k["G1"]
                dh_sigma = (-vk * sG1)[:, None]
                h1k = -sigma * sG1 - vk
                move = dv + np.sqrt(2.0) * self.z[k] * ds
                g += pi[:, k:k + 1] * (np.hstack([dh_theta, dh_beta, dh_sigma]) + h1k[:, None] * move)
            total = g.sum(axis=0)
            total[-1] *= sigma                             # d / d log sigma
        return -ll, -total


@dataclass
class ClmmFit:
    """A fitted cumulative link mixed model (clmm's parameters: thresholds, beta, sigma).

    ``vcov`` is the (thresholds, beta) block of the inverse negative Hessian, what emmeans uses;
    ``X_obs`` the fixed-effect design of every observation (for the EMM reference grid)."""

    response_levels: list
    design: Design
    theta: np.ndarray
    beta: np.ndarray
    sigma: float
    vcov: np.ndarray
    loglik: float
    n: int
    n_groups: int
    nagq: int
    info: dict
    X_obs: np.ndarray

    @property
    def threshold_names(self) -> list[str]:
        return threshold_names(self.response_levels)

    @property
    def singular(self) -> bool:
        return self.sigma < SINGULAR_SD

    def se(self) -> np.ndarray:
        return np.sqrt(np.diag(self.vcov))


def _data(df: pd.DataFrame, response: str, terms: list[str], group: str, levels, response_levels):
    cols = [response, *terms, group]
    check_columns(df, cols, "mixed ordinal model")
    y, observed = _response_codes(df[response], response_levels)
    design = make_design(df, terms, levels)
    X = design.matrix(df)
    codes, uniq = pd.factorize(df[group].astype(str), sort=True)
    n, J1 = len(y), len(observed) - 1
    S = sparse.csr_matrix((np.ones(n), (codes, np.arange(n))), shape=(len(uniq), n))
    T_up = np.zeros((n, J1))
    T_lo = np.zeros((n, J1))
    T_up[np.flatnonzero(y < J1), y[y < J1]] = 1.0
    T_lo[np.flatnonzero(y > 0), y[y > 0] - 1] = 1.0
    return _Data(y, X, codes, len(uniq), J1, S, T_up, T_lo), design, observed


def _hessian(lik: _Likelihood, psi: np.ndarray, step: float = 1e-5) -> np.ndarray:
    """Hessian of the negative log-likelihood by central differences of the analytic gradient."""
    P = len(psi)
    H = np.zeros((P, P))
    for k in range(P):
        e = np.zeros(P)
        e[k] = step * max(1.0, abs(psi[k]))
        gp, gm = lik.value_grad(psi + e)[1], lik.value_grad(psi - e)[1]
        H[:, k] = (gp - gm) / (2 * e[k])
    return (H + H.T) / 2


@one_blas_thread
def clmm(df: pd.DataFrame, response: str, terms: list[str], group: str = "participant", *,
         levels: dict | None = None, response_levels: list | None = None, nagq: int = 1) -> ClmmFit:
    """Fit ``clmm(response ~ terms + (1 | group), link = "logit", nAGQ = nagq)``.

    ``levels`` gives a factor term's levels (first = reference), ``response_levels`` the
    response's order (unobserved levels are left out). Starts from the fixed-effects model
    (clm) with sigma = 1, minimises by BFGS on the analytic gradient and polishes with Newton
    steps on the numerical Hessian. Raises ``OrdinalFitError`` when the model cannot be fitted.

    >>> fit = clmm(d, "attention", ["v_cond", "a_cond"], "participant", nagq=10)  # doctest: +SKIP
    """
    if not isinstance(nagq, (int, np.integer)) or nagq < 1:
        raise ValueError(f"nAGQ must be a positive integer (1 = Laplace), got {nagq!r}")
    data, design, observed = _data(df, response, terms, group, levels, response_levels)
    if data.n_groups < 2:
        raise OrdinalFitError(f"mixed ordinal model: {data.n_groups} level(s) of {group!r}; a random "
                              "intercept needs at least 2")
    fixed = clm(df, response, terms, levels=levels, response_levels=response_levels)
    lik = _Likelihood(data, nagq)
    start = np.concatenate([fixed.theta, fixed.beta, [0.0]])
    res = optimize.minimize(lik.value_grad, start, jac=True, method="BFGS",
                            options={"gtol": 1e-8, "maxiter": 500})
    psi = res.x
    singular = np.exp(psi[-1]) < SINGULAR_SD
    free = slice(None) if not singular else slice(0, len(psi) - 1)
    # Newton polish on one numerical Hessian (clmm's own convergence: |gradient| < 1e-6); the
    # steps are ~1e-6, too small to change the Hessian the SEs come from
    H = _hessian(lik, psi)
    for _ in range(5):
        val, g = lik.value_grad(psi)
        if np.max(np.abs(g[free])) < 1e-9:
            break
        try:
            step = np.linalg.solve(H[free, free], g[free])
        except np.linalg.LinAlgError:
            break
        cand = psi.copy()
        cand[free] -= step
        if lik.value_grad(cand, grad=False) > val + 1e-10:
            break
        psi = cand
    val, g = lik.value_grad(psi)
    if not np.isfinite(val) or np.max(np.abs(g[free])) > 1e-4:
        raise OrdinalFitError(f"mixed ordinal model: no convergence (max |gradient| "
                              f"{np.max(np.abs(g[free])):.3g}): estimates may be infinite (separation)")
    p_fixed = data.n_cuts + data.X.shape[1]
    if np.max(np.abs(psi[:p_fixed])) > BOUNDARY or np.exp(psi[-1]) > BOUNDARY:
        raise OrdinalFitError("separation: an estimate is effectively infinite (|log odds| > "
                              f"{BOUNDARY:g}; a response level never or always occurs in some cells)")
    block = H[:p_fixed, :p_fixed] if singular else H
    try:
        vcov = np.linalg.inv(block)[:p_fixed, :p_fixed]
    except np.linalg.LinAlgError as exc:
        raise OrdinalFitError("mixed ordinal model: the Hessian is singular: some parameters are "
                              "not identifiable") from exc
    if np.any(np.diag(vcov) <= 0):
        raise OrdinalFitError("mixed ordinal model: the Hessian is not positive definite at the "
                              "optimum: some parameters are not identifiable")
    info = {"iterations": int(res.nit), "max_abs_gradient": float(np.max(np.abs(g[free]))),
            "condition_hessian": float(np.linalg.cond(block))}
    return ClmmFit(observed, design, psi[:data.n_cuts], psi[data.n_cuts:p_fixed], float(np.exp(psi[-1])),
                   vcov, -float(val), len(data.y), data.n_groups, int(nagq), info, data.X)


def clmm_report(df: pd.DataFrame, response: str, terms: list[str], group: str = "participant", *,
                levels: dict | None = None, response_levels: list | None = None, nagq: int = 1,
                emm_terms: list[str] | None = None) -> dict:
    """What the report shows of one CLMM: coefficients (estimate, SE, Wald z, p), thresholds,
    the random-intercept SD, logLik, and the EMMs and Tukey contrasts of each factor in
    ``emm_terms`` (default: all terms), as ``emmeans(m, pairwise ~ term, adjust = "tukey")``.
    A model that cannot be estimated gives ``{"formula", "error"}``."""
    formula = f"{response} ~ {' + '.join(terms)} + (1 | {group})"
    try:
        fit = clmm(df, response, terms, group, levels=levels, response_levels=response_levels, nagq=nagq)
    except OrdinalFitError as exc:
        return {"formula": formula, "error": f"not estimable: {exc}"}
    se = fit.se()
    J1 = len(fit.theta)
    coefficients = []
    for k, name in enumerate(fit.design.columns):
        est, s = float(fit.beta[k]), float(se[J1 + k])
        coefficients.append({"name": name, "term": fit.design.term_of[k], "level": fit.design.level_of[k],
                             "estimate": est, "se": s, "z": est / s,
                             "p": float(2 * stats.norm.sf(abs(est / s)))})
    thresholds = [{"name": nm, "estimate": float(t), "se": float(se[j]), "z": float(t / se[j])}
                  for j, (nm, t) in enumerate(zip(fit.threshold_names, fit.theta))]
    emm = {}
    for term in emm_terms or terms:
        means, contrasts = emmeans_table(fit, term)
        emm[term] = {"emmeans": means, "contrasts": contrasts}
    return {"formula": formula, "n": fit.n, "n_groups": fit.n_groups, "group": group,
            "nagq": fit.nagq, "method": "Laplace" if fit.nagq == 1 else f"adaptive Gauss-Hermite, {fit.nagq} nodes",
            "response_levels": [_fmt(v) for v in fit.response_levels],
            "coefficients": coefficients, "thresholds": thresholds,
            "random_intercept_sd": fit.sigma, "loglik": fit.loglik,
            "aic": -2 * fit.loglik + 2 * (J1 + len(fit.beta) + 1),
            "converged": True, **fit.info,
            "warning": "singular fit: the random-intercept SD is estimated at 0 (the model "
                       "reduces to the fixed-effects one)" if fit.singular else None,
            "emmeans": emm}
