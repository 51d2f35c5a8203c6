"""Cumulative link mixed models: ``ordinal::clmm(y ~ x + (1 | participant), link = "logit")``, and
with two crossed grouping factors ``clmm(y ~ x + (1 | g1) + (1 | g2))`` (Laplace; the likelihood
is :mod:`analysis.clmm_crossed`, the fit, SEs and report below are shared).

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
from scipy import optimize, special, stats

from .clmm_crossed import CrossedLaplace
from .clmm_rows import ClmmData, cells, clmm_data, fixed_partials, valid
from .ordinal import (BOUNDARY, NO_CONVERGENCE, ONE_PREDICTOR_LEVEL, SEPARATION, Design, OrdinalFitError,
                      _fmt, clm, emmeans_table, threshold_names)
from .threads import one_blas_thread

SINGULAR_SD = 1e-4   # a random-intercept SD below this (logit units) is a singular fit


class _Likelihood:
    """The (negative) log-likelihood and its gradient in psi = (theta, beta, log sigma), with
    the conditional modes kept between calls as warm starts; ``zero[0]`` fixes sigma at 0."""

    n_sd = 1

    def __init__(self, data: ClmmData, nagq: int):
        if nagq < 1:
            raise ValueError(f"nAGQ must be a positive integer (1 = Laplace), got {nagq}")
        self.d, self.nagq = data, int(nagq)
        self.group, self.S, self.G = data.codes[0], data.S[0], data.n_levels[0]
        z, w = special.roots_hermite(self.nagq)          # for int exp(-z^2) g(z) dz
        self.z, self.logw = z, np.log(w) + z * z
        self.mode = np.zeros(self.G)
        self.zero = np.zeros(1, dtype=bool)

    def _rows(self, psi: np.ndarray, v_rows: np.ndarray, order: int):
        """Per-row quantities at the (per-row) random effect values ``v_rows``."""
        sigma = self.sds(psi)[0]
        return cells(self.d, psi, sigma * v_rows, order), sigma

    def sds(self, psi: np.ndarray) -> np.ndarray:
        return np.where(self.zero, 0.0, np.exp(psi[-1:]))

    def _modes(self, psi: np.ndarray) -> np.ndarray:
        """Each group's conditional mode of h, by Newton steps safeguarded by bisection.

        h'(v) = -sigma sum_i G1_i(sigma v) - v is strictly decreasing (h is concave) and, as
        |G1| <= 1 for the logit link, positive at v = -(sigma n_g + 1) and negative at
        sigma n_g + 1: each group's root lies in that bracket. A Newton step that leaves the
        current bracket is replaced by its midpoint, and the bracket shrinks at every step, so
        the iteration cannot cycle (undamped Newton steps did, issue 22). Hand-written:
        ``scipy.optimize`` brackets one scalar root at a time, and there is one per group."""
        sigma = self.sds(psi)[0]
        width = sigma * np.bincount(self.group, minlength=self.G) + 1.0
        lo, hi = -width, width.copy()
        v = np.clip(self.mode, lo, hi)
        for _ in range(200):
            r, _ = self._rows(psi, v[self.group], order=2)
            h1 = -sigma * (self.S @ r["G1"]) - v
            h2 = sigma * sigma * (self.S @ r["G2"]) - 1.0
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
        with np.errstate(all="ignore"):
            if not valid(self.d, psi):
                return (np.inf, np.zeros_like(psi)) if grad else np.inf
            vhat = self._modes(psi)
            r, sigma = self._rows(psi, vhat[self.group], order=3)
            sumG1, sumG2, sumG3 = self.S @ r["G1"], self.S @ r["G2"], self.S @ r["G3"]
            h2 = sigma ** 2 * sumG2 - 1.0                  # (G,) < 0
            h3 = -sigma ** 3 * sumG3
            s = 1.0 / np.sqrt(-h2)                         # (G,) scale of the quadrature
            nodes = vhat[:, None] + np.sqrt(2.0) * s[:, None] * self.z[None, :]   # (G, K)
            rk, _ = self._rows(psi, nodes[self.group], order=1)
            hk = (self.S @ rk["logP"]) - 0.5 * nodes ** 2     # (G, K)
            a = self.logw[None, :] + hk
            lse = special.logsumexp(a, axis=1)
            ll_g = np.log(np.sqrt(2.0) * s) + lse - 0.5 * np.log(2 * np.pi)
            ll = float(ll_g.sum())
            if not np.isfinite(ll):
                return (np.inf, np.zeros_like(psi)) if grad else np.inf
            if not grad:
                return -ll
            # partial derivatives at the mode, per group: of h' and h'' w.r.t. (theta, beta, sigma)
            X, Tu, Tl = self.d.X, self.d.T_up, self.d.T_lo
            dh1 = np.hstack([-sigma * (self.S @ fixed_partials(self.d, r, "G1", "du1", "dl1")),
                             (-sumG1 + sigma * vhat * sumG2)[:, None]])
            dh2 = np.hstack([sigma ** 2 * (self.S @ fixed_partials(self.d, r, "G2", "du2", "dl2")),
                             (2 * sigma * sumG2 - sigma ** 2 * vhat * sumG3)[:, None]])
            dv = -dh1 / h2[:, None]                        # (G, P) d mode / d phi
            ds = 0.5 * s[:, None] ** 3 * (dh2 + h3[:, None] * dv)
            pi = np.exp(a - lse[:, None])                  # (G, K) normalised node weights
            g = ds / s[:, None]
            K = self.nagq
            for k in range(K):
                vk = nodes[:, k]
                rk_k = {key: val[:, k] for key, val in rk.items()}
                dh_theta = self.S @ (Tu * rk_k["fu"][:, None] - Tl * rk_k["fl"][:, None])
                dh_beta = -(self.S @ (X * rk_k["G1"][:, None]))
                sG1 = self.S @ rk_k["G1"]
                dh_sigma = (-vk * sG1)[:, None]
                h1k = -sigma * sG1 - vk
                move = dv + np.sqrt(2.0) * self.z[k] * ds
                g += pi[:, k:k + 1] * (np.hstack([dh_theta, dh_beta, dh_sigma]) + h1k[:, None] * move)
            total = g.sum(axis=0)
            total[-1] *= sigma                             # d / d log sigma (0 when fixed at 0)
        return -ll, -total


@dataclass
class ClmmFit:
    """A fitted cumulative link mixed model (clmm's parameters: thresholds, beta, and one
    random-intercept SD per grouping factor in ``groups``).

    ``vcov`` is the (thresholds, beta) block of the inverse negative Hessian, what emmeans uses;
    ``X_obs`` the fixed-effect design of every observation (for the EMM reference grid)."""

    response_levels: list
    design: Design
    theta: np.ndarray
    beta: np.ndarray
    sds: np.ndarray
    groups: list[str]
    n_levels: list[int]
    vcov: np.ndarray
    loglik: float
    n: int
    nagq: int
    info: dict
    X_obs: np.ndarray

    @property
    def threshold_names(self) -> list[str]:
        return threshold_names(self.response_levels)

    @property
    def sigma(self) -> float:
        """The first grouping factor's SD (the participant's)."""
        return float(self.sds[0])

    @property
    def n_groups(self) -> int:
        return self.n_levels[0]

    @property
    def singular_groups(self) -> list[str]:
        return [g for g, sd in zip(self.groups, self.sds) if sd < SINGULAR_SD]

    @property
    def singular(self) -> bool:
        return bool(self.singular_groups)

    def se(self) -> np.ndarray:
        return np.sqrt(np.diag(self.vcov))


def _hessian(lik, psi: np.ndarray, free: np.ndarray, step: float = 1e-5) -> np.ndarray:
    """Hessian of the negative log-likelihood in the free components, by central differences of
    the analytic gradient."""
    idx = np.flatnonzero(free)
    H = np.zeros((len(idx), len(idx)))
    for col, k in enumerate(idx):
        e = np.zeros(len(psi))
        e[k] = step * max(1.0, abs(psi[k]))
        gp, gm = lik.value_grad(psi + e)[1], lik.value_grad(psi - e)[1]
        H[:, col] = (gp - gm)[idx] / (2 * e[k])
    return (H + H.T) / 2


NEAR_ZERO_SD = 1e-2   # an SD below this is tried at exactly 0 (the boundary)
PROBE_SD = 0.05       # ... and left there unless the likelihood rises from 0 to this SD


def _minimise(lik, psi: np.ndarray, free: np.ndarray, p_fixed: int, stop_near_zero: bool):
    """BFGS on the analytic gradient over the free components of psi; (psi, iterations, whether
    it stopped early). With ``stop_near_zero`` it stops as soon as a free SD falls below
    NEAR_ZERO_SD: the likelihood is even in each SD, flat at 0, and BFGS in log SD would only
    crawl towards the boundary."""
    def full(x):
        out = psi.copy()
        out[free] = x
        return out

    def f(x):
        val, g = lik.value_grad(full(x))
        return val, g[free]

    early = []

    def near_zero(intermediate_result):
        sds = lik.sds(full(intermediate_result.x))
        if np.any((sds < NEAR_ZERO_SD) & free[p_fixed:]):
            early.append(True)
            raise StopIteration

    res = optimize.minimize(f, psi[free], jac=True, method="BFGS", options={"gtol": 1e-8, "maxiter": 500},
                            callback=near_zero if stop_near_zero else None)
    return full(res.x), int(res.nit), bool(early)


def _fit(lik, start: np.ndarray, p_fixed: int):
    """The optimum, with every SD whose optimum is the boundary fixed at exactly 0: an SD that
    falls below NEAR_ZERO_SD is fixed at 0 and the rest refitted; it stays there unless the
    likelihood then rises when that SD alone moves to PROBE_SD (the likelihood is even in each
    SD, so 0 is a stationary point, a maximum along the SD when it falls from 0), in which case
    the fit runs on with it free. Returns (psi, free mask, iterations)."""
    free = np.ones(len(start), dtype=bool)
    psi, iterations, rerun = _minimise(lik, start, free, p_fixed, stop_near_zero=True)
    probed = set()
    while True:
        sds = lik.sds(psi)
        near = [k for k in np.argsort(sds) if free[p_fixed + k] and sds[k] < NEAR_ZERO_SD and k not in probed]
        if not near:
            break
        k = int(near[0])
        probed.add(k)
        lik.zero[k] = True
        free[p_fixed + k] = False
        psi, nit, _ = _minimise(lik, psi, free, p_fixed, stop_near_zero=True)
        iterations += nit
        rerun = True
        at_zero = lik.value_grad(psi, grad=False)
        probe = psi.copy()
        probe[p_fixed + k] = np.log(PROBE_SD)
        lik.zero[k] = False
        rises = lik.value_grad(probe, grad=False) < at_zero - 1e-9
        if rises:                                       # an interior optimum: fit on with it free
            free[p_fixed + k] = True
            psi, nit, _ = _minimise(lik, probe, free, p_fixed, stop_near_zero=False)
            iterations += nit
        else:
            lik.zero[k] = True
        lik.value_grad(psi, grad=False)                    # the modes back at psi
    if rerun:
        # converge fully once more (an early stop may have left the rest short of the optimum)
        psi, nit, _ = _minimise(lik, psi, free, p_fixed, stop_near_zero=False)
        iterations += nit
    return psi, free, iterations


@one_blas_thread
def clmm(df: pd.DataFrame, response: str, terms: list[str], group: str | list[str] = "participant", *,
         levels: dict | None = None, response_levels: list | None = None, nagq: int = 1) -> ClmmFit:
    """Fit ``clmm(response ~ terms + (1 | group), link = "logit", nAGQ = nagq)``, or with two
    grouping factors ``group = [g1, g2]`` the crossed ``clmm(response ~ terms + (1 | g1) + (1 |
    g2))`` by the Laplace approximation (:mod:`analysis.clmm_crossed`; nAGQ > 1 is refused, as
    clmm refuses it).

    ``levels`` gives a factor term's levels (first = reference), ``response_levels`` the
    response's order (unobserved levels are left out). Starts from the fixed-effects model
    (clm) with every SD = 1, minimises by BFGS on the analytic gradient, fixes at 0 an SD whose
    optimum is the boundary (a singular fit), and polishes with Newton steps on the numerical
    Hessian. Raises ``OrdinalFitError`` when the model cannot be fitted.

    >>> fit = clmm(d, "attention", ["v_cond", "a_cond"], ["participant", "animation"])  # doctest: +SKIP
    """
    groups = [group] if isinstance(group, str) else list(group)
    if not isinstance(nagq, (int, np.integer)) or nagq < 1:
        raise ValueError(f"nAGQ must be a positive integer (1 = Laplace), got {nagq!r}")
    if len(groups) not in (1, 2) or len(set(groups)) != len(groups):
        raise ValueError(f"mixed ordinal model: one or two distinct grouping factors, got {groups}")
    if len(groups) == 2 and nagq != 1:
        raise ValueError(f"nAGQ = {nagq} needs a single grouping factor (as in ordinal::clmm); crossed "
                         "random effects are fitted by the Laplace approximation (nAGQ = 1)")
    data, design, observed = clmm_data(df, response, terms, groups, levels, response_levels)
    for g, n_levels in zip(groups, data.n_levels):
        if n_levels < 2:
            raise OrdinalFitError(f"mixed ordinal model: {n_levels} level(s) of {g!r}; a random "
                                  "intercept needs at least 2", ONE_PREDICTOR_LEVEL)
    fixed = clm(df, response, terms, levels=levels, response_levels=response_levels)
    lik = _Likelihood(data, nagq) if len(groups) == 1 else CrossedLaplace(data)
    p_fixed = data.n_fixed
    start = np.concatenate([fixed.theta, fixed.beta, np.zeros(lik.n_sd)])
    psi, free, nit = _fit(lik, start, p_fixed)
    # Newton polish on one numerical Hessian (clmm's own convergence: |gradient| < 1e-6); the
    # steps are ~1e-6, too small to change the Hessian the SEs come from
    H = _hessian(lik, psi, free)
    for _ in range(5):
        val, g = lik.value_grad(psi)
        if np.max(np.abs(g[free])) < 1e-9:
            break
        try:
            step = np.linalg.solve(H, g[free])
        except np.linalg.LinAlgError:
            break
        cand = psi.copy()
        cand[free] -= step
        if lik.value_grad(cand, grad=False) > val + 1e-10:
            lik.value_grad(psi, grad=False)                # the modes back at psi
            break
        psi = cand
    val, g = lik.value_grad(psi)
    if not np.isfinite(val) or np.max(np.abs(g[free])) > 1e-4:
        raise OrdinalFitError(f"mixed ordinal model: no convergence (max |gradient| "
                              f"{np.max(np.abs(g[free])):.3g}): estimates may be infinite (separation)",
                              NO_CONVERGENCE)
    sds = lik.sds(psi)
    if np.max(np.abs(psi[:p_fixed])) > BOUNDARY or np.max(sds) > BOUNDARY:
        raise OrdinalFitError("separation: an estimate is effectively infinite (|log odds| > "
                              f"{BOUNDARY:g}; a response level never or always occurs in some cells)",
                              SEPARATION)
    try:
        vcov = np.linalg.inv(H)[:p_fixed, :p_fixed]
    except np.linalg.LinAlgError as exc:
        raise OrdinalFitError("mixed ordinal model: the Hessian is singular: some parameters are "
                              "not identifiable") from exc
    if np.any(np.diag(vcov) <= 0):
        raise OrdinalFitError("mixed ordinal model: the Hessian is not positive definite at the "
                              "optimum: some parameters are not identifiable")
    info = {"iterations": nit, "max_abs_gradient": float(np.max(np.abs(g[free]))),
            "condition_hessian": float(np.linalg.cond(H))}
    return ClmmFit(observed, design, psi[:data.n_cuts], psi[data.n_cuts:p_fixed], sds, groups,
                   list(data.n_levels), vcov, -float(val), len(data.y), int(nagq), info, data.X)


def _formula(response: str, terms: list[str], groups: list[str]) -> str:
    return f"{response} ~ {' + '.join(terms)} + " + " + ".join(f"(1 | {g})" for g in groups)


def _singular_warning(fit: ClmmFit) -> str | None:
    if not fit.singular:
        return None
    if len(fit.groups) == 1:
        return ("singular fit: the random-intercept SD is estimated at 0 (the model reduces to the "
                "fixed-effects one)")
    which = " and ".join(fit.singular_groups)
    return (f"singular fit: the {which} random-intercept SD is estimated at 0 (the model reduces to "
            f"one without {'it' if len(fit.singular_groups) == 1 else 'them'})")


def clmm_report(df: pd.DataFrame, response: str, terms: list[str], group: str | list[str] = "participant", *,
                levels: dict | None = None, response_levels: list | None = None, nagq: int = 1,
                emm_terms: list[str] | None = None) -> dict:
    """What the report shows of one CLMM: coefficients (estimate, SE, Wald z, p), thresholds,
    the random-intercept SD of each grouping factor (``random_effects``; the first factor's also
    as ``random_intercept_sd``), logLik, and the EMMs and Tukey contrasts of each factor in
    ``emm_terms`` (default: all terms), as ``emmeans(m, pairwise ~ term, adjust = "tukey")``.
    ``group`` is one grouping factor or two crossed ones (Laplace). A model that cannot be
    estimated gives ``{"formula", "estimable": False, "reason", "error"}``."""
    groups = [group] if isinstance(group, str) else list(group)
    formula = _formula(response, terms, groups)
    try:
        fit = clmm(df, response, terms, groups, levels=levels, response_levels=response_levels, nagq=nagq)
    except OrdinalFitError as exc:
        return {"formula": formula, "estimable": False, "reason": exc.reason, "error": f"not estimable: {exc}"}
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
    return {"formula": formula, "n": fit.n, "n_groups": fit.n_groups, "group": groups[0], "groups": groups,
            "nagq": fit.nagq, "method": "Laplace" if fit.nagq == 1 else f"adaptive Gauss-Hermite, {fit.nagq} nodes",
            "response_levels": [_fmt(v) for v in fit.response_levels],
            "coefficients": coefficients, "thresholds": thresholds,
            "random_intercept_sd": fit.sigma,
            "random_effects": [{"group": g, "sd": float(sd), "variance": float(sd) ** 2, "n_levels": int(k)}
                               for g, sd, k in zip(fit.groups, fit.sds, fit.n_levels)],
            "loglik": fit.loglik,
            "aic": -2 * fit.loglik + 2 * (J1 + len(fit.beta) + len(fit.groups)),
            "converged": True, **fit.info, "warning": _singular_warning(fit), "emmeans": emm}
