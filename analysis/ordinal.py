"""Ordered logistic regression (logit link, proportional odds), exact maximum likelihood as
``ordinal::clm``, and what the paper reports from it.

The model (clm's parametrisation)::

    logit P(Y <= j | x) = theta_j - x' beta,    j = 1 .. J-1,  theta_1 < ... < theta_{J-1}

with treatment-coded predictors (the first level is the reference, as R's default contrasts).
statsmodels' ``OrderedModel`` fits the same proportional-odds model with the same sign
convention (``F(cut_j - x'beta)``, no intercept; ``MASS::polr`` and SPSS/Stata's ologit write
``x'beta`` the same way, some texts use ``theta_j + x'beta``), but parametrises the cut points as
the first one followed by log increments, and maximises with BFGS on numerical derivatives: it
stops around 1e-5 from the optimum and, on our models, takes ~10 times as long. So we fit with
Newton-Raphson on clm's own parameters (thresholds, beta) with the analytic gradient and Hessian,
as clm does, and use ``OrderedModel`` as the independent cross-check in the tests (its
coefficients and cluster-robust SEs agree); estimates, the Hessian-based SEs, z and p equal clm's.

Written by hand because no Python library does them:
- nominal effects (partial proportional odds, clm's ``nominal =``): the threshold of cut j is
  ``N_i' Theta[:, j]`` for a nominal design N (an intercept plus the dummies of the term made
  nominal); :func:`nominal_test` is ``ordinal::nominal_test``, the LRT of each term made nominal;
- profile-likelihood confidence limits (``confint(clm)``): roots of the signed likelihood root;
- estimated marginal means on the latent scale and Tukey-adjusted pairwise contrasts (as
  ``pairs(emmeans(m, ~ x), adjust = "tukey")``; emmeans' ``mode = "latent"`` for clm gives
  ``x' beta - mean(theta)``), z tests, Tukey p from the studentized range with df = inf;
- predicted probabilities per level with delta-method SEs (as emmeans ``mode = "prob"``);
- participant-clustered sandwich SEs, ``G / (G - 1) * H^-1 B H^-1`` (the small-sample factor of
  Stata's ``ologit, vce(cluster)`` and of ``sandwich::vcovCL(type = "HC0", cadjust = TRUE)``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import optimize, special, stats

Z95 = float(stats.norm.ppf(0.975))
BOUNDARY = 20.0   # |parameter| beyond which a logit-scale estimate is effectively infinite


MIN_CLUSTERS = 20  # below this many clusters the sandwich SEs are too variable to trust
MAX_ITER = 200    # Newton-Raphson iterations before a fit is declared not converged
# Why a model is not estimable, as results.json and the report say it ("not estimable: ...").
ONE_RESPONSE_LEVEL, ONE_PREDICTOR_LEVEL = "one response level", "one predictor level"
SEPARATION, SINGULAR, NO_CONVERGENCE = "separation", "singular fit", "no convergence"


class OrdinalFitError(ValueError):
    """The model cannot be fitted (too few levels, no convergence, singular Hessian).
    ``reason`` is the short cause the report prints ("not estimable: <reason>")."""

    def __init__(self, message: str, reason: str = SINGULAR) -> None:
        super().__init__(message)
        self.reason = reason


# ---------------------------------------------------------------- likelihood (by hand) ----
def _cell_probs(eta_up: np.ndarray, eta_lo: np.ndarray) -> np.ndarray:
    """P(lo < latent <= up) = F(up) - F(lo), accurate in both tails."""
    left = special.expit(eta_up) - special.expit(eta_lo)
    right = special.expit(-eta_lo) - special.expit(-eta_up)
    return np.where(eta_lo > 0, right, left)


def _loglik_parts(psi: np.ndarray, y: np.ndarray, X: np.ndarray, N: np.ndarray,
                  offset: np.ndarray, n_cuts: int, w: np.ndarray, derivs: bool = True):
    """Log-likelihood (and per-row scores, Hessian) of the cumulative logit model.

    ``psi`` = (Theta as cut-major (n_cuts, q) flattened, beta (p)); rows are distinct patterns
    of response and design, ``w`` (m,) how many observations share each. ``y`` codes 0..J-1
    (m,); ``X`` (m, p) location design; ``N`` (m, q) nominal design (a column of ones for plain
    proportional odds); ``offset`` (m,) added to x'beta. Returns ``(ll, G, H)`` with ``G``
    (m, P) the score of ONE observation of each pattern and ``H`` the weighted Hessian.
    """
    m, q = N.shape
    p = X.shape[1]
    theta = psi[: n_cuts * q].reshape(n_cuts, q)
    beta = psi[n_cuts * q:]
    cuts = N @ theta.T                                   # (m, n_cuts): row-specific thresholds
    lin = X @ beta + offset                              # (m,)
    idx = np.arange(m)
    has_up, has_lo = y < n_cuts, y > 0
    eta_up = np.where(has_up, cuts[idx, np.minimum(y, n_cuts - 1)] - lin, np.inf)
    eta_lo = np.where(has_lo, cuts[idx, np.maximum(y - 1, 0)] - lin, -np.inf)
    prob = _cell_probs(eta_up, eta_lo)
    if np.any(prob <= 0) or not np.all(np.isfinite(prob)):
        return -np.inf, None, None
    ll = float(w @ np.log(prob))
    if not derivs:
        return ll, None, None
    F_up, F_lo = special.expit(eta_up), special.expit(eta_lo)
    f_up, f_lo = F_up * (1 - F_up), F_lo * (1 - F_lo)          # logistic density; 0 at +-inf
    d_up, d_lo = f_up * (1 - 2 * F_up), f_lo * (1 - 2 * F_lo)  # its derivative
    P = n_cuts * q + p
    A_up, A_lo = np.zeros((m, P)), np.zeros((m, P))            # d eta / d psi per row
    for j in range(n_cuts):
        A_up[y == j, j * q:(j + 1) * q] = N[y == j]
        A_lo[y == j + 1, j * q:(j + 1) * q] = N[y == j + 1]
    A_up[:, n_cuts * q:] = -X
    A_lo[:, n_cuts * q:] = -X
    G = (f_up / prob)[:, None] * A_up - (f_lo / prob)[:, None] * A_lo   # (m, P) scores
    H = (A_up.T * (w * d_up / prob)) @ A_up - (A_lo.T * (w * d_lo / prob)) @ A_lo - (G.T * w) @ G
    return ll, G, H


def _newton(psi: np.ndarray, y, X, N, offset, n_cuts, w, max_iter: int | None = None, tol: float = 1e-10):
    """Maximise the log-likelihood from ``psi`` by Newton-Raphson with step halving (and a
    Levenberg shift when the Hessian is not negative definite). Returns (psi, ll, G, H, info)."""
    max_iter = MAX_ITER if max_iter is None else max_iter
    ll, G, H = _loglik_parts(psi, y, X, N, offset, n_cuts, w)
    if not np.isfinite(ll):
        raise OrdinalFitError("starting values give a zero-probability observation")
    it = 0
    for it in range(1, max_iter + 1):
        grad = w @ G
        if np.max(np.abs(grad)) < tol:
            return psi, ll, G, H, {"iterations": it - 1, "max_abs_gradient": float(np.max(np.abs(grad)))}
        shift = 0.0
        while True:  # Levenberg: shift -H until it is positive definite (an ascent direction)
            try:
                chol = np.linalg.cholesky(-H + shift * np.eye(len(psi)))
                step = np.linalg.solve(chol.T, np.linalg.solve(chol, grad))
                break
            except np.linalg.LinAlgError:
                shift = max(1e-8, shift * 10)
                if shift > 1e12:
                    raise OrdinalFitError("the Hessian cannot be made definite: the model is "
                                          "not identifiable", SINGULAR) from None
        decrement = float(grad @ step)   # ~ twice the log-likelihood still to gain
        if decrement < 1e-15:            # below what a double can resolve in the log-likelihood
            return psi, ll, G, H, {"iterations": it - 1, "max_abs_gradient": float(np.max(np.abs(grad)))}
        t = 1.0
        while t > 1e-12:
            cand = psi + t * step
            ll_c = _loglik_parts(cand, y, X, N, offset, n_cuts, w, derivs=False)[0]
            if np.isfinite(ll_c) and ll_c >= ll - 1e-12:
                break
            t /= 2
        else:
            break
        _, G_c, H_c = _loglik_parts(cand, y, X, N, offset, n_cuts, w)
        stalled = abs(ll_c - ll) < 1e-14 and np.max(np.abs(w @ G_c)) >= np.max(np.abs(grad))
        psi, ll, G, H = cand, ll_c, G_c, H_c
        if stalled:
            break
    grad = w @ G
    info = {"iterations": it, "max_abs_gradient": float(np.max(np.abs(grad)))}
    try:
        decrement = float(grad @ np.linalg.solve(-H, grad))
    except np.linalg.LinAlgError:
        decrement = np.inf
    # converged when the gradient is ~0 (clm's gradTol 1e-6) or no Newton step can raise the
    # log-likelihood by 1e-9 any more (the gradient of a 36,000-row likelihood is rounding noise)
    if info["max_abs_gradient"] > 1e-6 and not 0 <= decrement < 1e-9:
        raise OrdinalFitError(f"no convergence (max |gradient| {info['max_abs_gradient']:.3g} "
                              f"after {it} iterations): estimates may be infinite (separation)",
                              NO_CONVERGENCE)
    return psi, ll, G, H, info


def _patterns(y: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Distinct rows of (y, X): ``(y_u, X_u, counts, inverse)`` with ``inverse`` mapping each
    observation to its row. A model of factors has few patterns (levels x responses), so the
    likelihood costs the same for 20 or 2,000 participants."""
    rows = np.column_stack([y.astype(float), X])
    uniq, inverse, counts = np.unique(rows, axis=0, return_inverse=True, return_counts=True)
    return uniq[:, 0].astype(int), uniq[:, 1:], counts.astype(float), inverse.ravel()


def _start(y: np.ndarray, n_cuts: int, q: int, p: int) -> np.ndarray:
    """Thresholds at the logits of the marginal cumulative proportions; other parameters 0."""
    cum = np.cumsum(np.bincount(y, minlength=n_cuts + 1))[:-1] / len(y)
    cum = np.clip(cum, 1e-3, 1 - 1e-3)
    theta = np.zeros((n_cuts, q))
    theta[:, 0] = np.maximum.accumulate(special.logit(cum) + np.arange(n_cuts) * 1e-3)
    return np.concatenate([theta.ravel(), np.zeros(p)])


# ---------------------------------------------------------------------- the fitted model ----
@dataclass
class Design:
    """Treatment-coded design of some factor (or numeric) terms; a term in ``poly`` gets R's
    orthogonal polynomial contrasts instead (``contr.poly``: what R uses for an *ordered*
    factor, as the authors' ``attention.R`` has it)."""

    terms: list[str]
    levels: dict[str, list[str] | None]              # None for a numeric term
    columns: list[str] = field(default_factory=list)  # R-style names, e.g. "groupgenerated_pre"
    term_of: list[str] = field(default_factory=list)  # the term of each column
    level_of: list[str | None] = field(default_factory=list)
    poly: tuple[str, ...] = ()

    def matrix(self, df: pd.DataFrame) -> np.ndarray:
        cols = []
        for term in self.terms:
            levels = self.levels[term]
            if levels is None:
                cols.append(df[term].to_numpy(dtype=float)[:, None])
            else:
                values = df[term].astype(str).to_numpy()
                dummies = np.column_stack([values == lvl for lvl in levels]).astype(float)
                cols.append(dummies @ contr_poly(len(levels)) if term in self.poly else dummies[:, 1:])
        return np.hstack(cols) if cols else np.zeros((len(df), 0))


def contr_poly(k: int) -> np.ndarray:
    """R's ``contr.poly(k)``: orthonormal polynomial contrasts of k equally spaced levels,
    (k, k - 1), columns .L, .Q, .C, ^4, ... (QR of the centred powers, signs as R's)."""
    x = np.arange(1, k + 1, dtype=float)
    powers = np.vander(x - x.mean(), k, increasing=True)       # (k, k): 1, x, x^2, ...
    q, r = np.linalg.qr(powers)
    z = q * np.sign(np.diag(r))                                 # R: qr.qy(QR, diag(R)), normalised
    return z[:, 1:]


def poly_names(k: int) -> list[str]:
    """R's column names of ``contr.poly(k)``: .L, .Q, .C, then ^4, ^5, ..."""
    return [".L", ".Q", ".C"][: k - 1] + [f"^{d}" for d in range(4, k)]


def make_design(df: pd.DataFrame, terms: list[str], levels: dict[str, list[str]] | None = None,
                poly: tuple[str, ...] = ()) -> Design:
    """The design of ``terms``: a factor term uses ``levels[term]`` (first = reference), else its
    categorical order, else sorted values; a numeric column stays numeric; a term in ``poly``
    gets polynomial contrasts (R's ordered factor). Unknown levels raise."""
    levels = dict(levels or {})
    design = Design(list(terms), {}, poly=tuple(poly))
    for term in terms:
        if term not in df.columns:
            raise ValueError(f"ordinal model: no column {term!r}")
        col = df[term]
        if term not in levels and pd.api.types.is_numeric_dtype(col) and not pd.api.types.is_bool_dtype(col):
            design.levels[term] = None
            design.columns.append(term)
            design.term_of.append(term)
            design.level_of.append(None)
            continue
        lv = levels.get(term)
        if lv is None:
            lv = [str(c) for c in col.cat.categories] if isinstance(col.dtype, pd.CategoricalDtype) \
                else sorted(col.astype(str).unique())
        lv = [str(x) for x in lv]
        unknown = sorted(set(col.astype(str)) - set(lv))
        if unknown:
            raise ValueError(f"ordinal model: column {term!r} holds unknown level(s) {unknown}; "
                             f"expected one of {lv}")
        present = [x for x in lv if (col.astype(str) == x).any()]
        if len(present) < 2:
            raise OrdinalFitError(f"ordinal model: {term!r} has fewer than 2 observed levels "
                                 f"({present or 'none'})", ONE_PREDICTOR_LEVEL)
        design.levels[term] = present
        if term in design.poly:
            for name in poly_names(len(present)):
                design.columns.append(f"{term}{name}")
                design.term_of.append(term)
                design.level_of.append(name)
            continue
        for lvl in present[1:]:
            design.columns.append(f"{term}{lvl}")
            design.term_of.append(term)
            design.level_of.append(lvl)
    return design


@dataclass
class OrdinalFit:
    """A fitted cumulative logit model (clm's parameters: thresholds then beta)."""

    response_levels: list
    design: Design
    theta: np.ndarray          # (J-1,)
    beta: np.ndarray           # (p,)
    vcov: np.ndarray           # (J-1+p, J-1+p), inverse of the negative Hessian
    loglik: float
    n: int
    info: dict
    scores: np.ndarray         # (n, J-1+p) per-observation scores at the optimum
    hessian: np.ndarray
    y: np.ndarray              # (m,) response codes 0..J-1 of the distinct patterns
    X: np.ndarray              # (m, p) their design rows
    w: np.ndarray              # (m,) observations per pattern
    X_obs: np.ndarray          # (n, p) the design of every observation

    @property
    def threshold_names(self) -> list[str]:
        return threshold_names(self.response_levels)

    @property
    def n_params(self) -> int:
        return len(self.theta) + len(self.beta)

    @property
    def aic(self) -> float:
        return -2 * self.loglik + 2 * self.n_params

    def se(self, vcov: np.ndarray | None = None) -> np.ndarray:
        return np.sqrt(np.diag(self.vcov if vcov is None else vcov))

    def cluster_vcov(self, groups: np.ndarray) -> np.ndarray:
        """Cluster-robust covariance ``G/(G-1) H^-1 B H^-1`` with B the outer products of the
        per-cluster summed scores."""
        groups = np.asarray(groups)
        codes, uniq = pd.factorize(groups)
        g = len(uniq)
        if g < 2:
            raise ValueError("clustered SEs need at least 2 clusters")
        sums = np.zeros((g, self.scores.shape[1]))
        np.add.at(sums, codes, self.scores)
        bread = self.vcov
        return g / (g - 1) * bread @ (sums.T @ sums) @ bread


def _fmt(value) -> str:
    if isinstance(value, (float, np.floating)) and float(value).is_integer():
        return str(int(value))
    return str(value)


def threshold_names(levels) -> list[str]:
    """The cut points' names as R prints them: ``"1|2"``, ``"2|3"``, ... between the response levels."""
    return [f"{_fmt(levels[j])}|{_fmt(levels[j + 1])}" for j in range(len(levels) - 1)]


def _response_codes(values: pd.Series, levels: list | None) -> tuple[np.ndarray, list]:
    """Codes 0..J-1 for the observed response levels, in order. Unobserved levels are left out
    (their thresholds would not be identifiable); values outside ``levels`` raise."""
    if levels is None:
        levels = sorted(values.unique())
    unknown = sorted(set(values) - set(levels), key=str)
    if unknown:
        raise ValueError(f"ordinal model: response value(s) {unknown} not among the levels {list(levels)}")
    observed = [lv for lv in levels if (values == lv).any()]
    if len(observed) < 2:
        raise OrdinalFitError(f"ordinal model: the response has {len(observed)} observed level(s) "
                              f"({[_fmt(v) for v in observed]}); needs 2", ONE_RESPONSE_LEVEL)
    lookup = {lv: i for i, lv in enumerate(observed)}
    return values.map(lookup).to_numpy(dtype=int), observed


def check_columns(df: pd.DataFrame, cols: list[str], what: str) -> None:
    """Raise ValueError, naming ``what`` model, when a column of ``cols`` is missing from ``df``
    or holds a missing value (the first five rows named)."""
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ValueError(f"{what}: missing column(s) {missing}")
    if df[cols].isna().any().any():
        bad = df.index[df[cols].isna().any(axis=1)][:5].tolist()
        raise ValueError(f"{what}: missing values in {cols} at row(s) {bad}")


def clm(df: pd.DataFrame, response: str, terms: list[str], *, levels: dict | None = None,
        response_levels: list | None = None, poly: tuple[str, ...] = ()) -> OrdinalFit:
    """Fit ``clm(response ~ terms, data = df)`` (logit link, flexible thresholds).

    ``levels`` gives a factor term's levels (first = reference); ``response_levels`` the order
    of the response (default: sorted values). Rows with a missing value are an error.
    """
    cols = [response, *terms]
    check_columns(df, cols, "ordinal model")
    y, observed = _response_codes(df[response], response_levels)
    design = make_design(df, terms, levels, poly)
    X_obs = design.matrix(df)
    n_cuts = len(observed) - 1
    start = _start(y, n_cuts, 1, X_obs.shape[1])
    y, X, w, inverse = _patterns(y, X_obs)
    psi, ll, G, H, info = _newton(start, y, X, np.ones((len(y), 1)), np.zeros(len(y)), n_cuts, w)
    try:
        vcov = np.linalg.inv(-H)
    except np.linalg.LinAlgError as exc:
        raise OrdinalFitError("the Hessian is singular: some parameters are not identifiable",
                              SINGULAR) from exc
    info["condition_hessian"] = float(np.linalg.cond(-H))
    return OrdinalFit(observed, design, psi[:n_cuts], psi[n_cuts:], vcov, ll, len(df), info,
                      G[inverse], H, y, X, w, X_obs)


# ------------------------------------------------------------------------- inference ----
def _refit_fixed(fit: OrdinalFit, k: int, value: float, start: np.ndarray) -> tuple[float, np.ndarray]:
    """Profile log-likelihood at beta_k = value (the others re-maximised from ``start``)."""
    keep = [i for i in range(fit.X.shape[1]) if i != k]
    X = fit.X[:, keep]
    offset = fit.X[:, k] * value
    psi, ll, *_ = _newton(start, fit.y, X, np.ones((len(fit.y), 1)), offset, len(fit.theta), fit.w)
    return ll, psi


def profile_ci(fit: OrdinalFit, k: int, level: float = 0.95) -> tuple[float | None, float | None]:
    """Profile-likelihood confidence limits for beta_k, as ``confint(clm)``: where the signed
    likelihood root ``sign(b - b^) sqrt(2 (l^ - l_p(b)))`` equals the normal quantiles. None when
    the profile does not reach the cut-off within 30 SEs (an infinite limit)."""
    z = float(stats.norm.ppf(0.5 + level / 2))
    b_hat = fit.beta[k]
    se = fit.se()[len(fit.theta) + k]
    keep = [i for i in range(len(fit.beta)) if i != k]
    base = np.concatenate([fit.theta, fit.beta[keep]])
    limits = []
    for sign in (-1.0, 1.0):
        cache = {"psi": base.copy()}

        def root(b: float) -> float:
            ll, psi = _refit_fixed(fit, k, b, cache["psi"])
            cache["psi"] = psi
            return np.sign(b - b_hat) * np.sqrt(max(0.0, 2 * (fit.loglik - ll))) - sign * z

        inner, outer, found = b_hat, b_hat + sign * z * se, None
        for _ in range(30):
            try:
                value = root(outer)
            except OrdinalFitError:
                break
            if sign * value > 0:
                found = outer
                break
            inner, outer = outer, outer + sign * se
        if found is None:
            limits.append(None)
            continue
        cache["psi"] = base.copy()
        try:
            limits.append(float(optimize.brentq(root, min(inner, found), max(inner, found), xtol=1e-12)))
        except OrdinalFitError:  # the profile fit failed inside the bracket: no finite limit
            limits.append(None)
    return limits[0], limits[1]


def coefficient_table(fit: OrdinalFit, *, ci: str = "profile", vcov: np.ndarray | None = None) -> list[dict]:
    """clm's coefficient table: estimate, SE, z, p (two-sided normal) and the 95 % CI
    (``"profile"`` as ``confint(m)``, ``"wald"`` as ``confint(m, type = "Wald")``). With
    ``vcov`` (e.g. clustered) the CI is Wald on that covariance."""
    se_all = fit.se(vcov)
    out = []
    for k, name in enumerate(fit.design.columns):
        est, se = float(fit.beta[k]), float(se_all[len(fit.theta) + k])
        zval = est / se
        rec = {"name": name, "term": fit.design.term_of[k], "level": fit.design.level_of[k],
               "estimate": est, "se": se, "z": zval, "p": float(2 * stats.norm.sf(abs(zval)))}
        if ci == "profile" and vcov is None:
            lo, hi = profile_ci(fit, k)
            rec.update(conf_low=lo, conf_high=hi, ci_method="profile")
        else:
            rec.update(conf_low=est - Z95 * se, conf_high=est + Z95 * se, ci_method="wald")
        # odds ratios: exp of the log-odds and of its interval's limits (an infinite limit: None)
        rec.update(odds_ratio=float(np.exp(est)),
                   or_conf_low=None if rec["conf_low"] is None else float(np.exp(rec["conf_low"])),
                   or_conf_high=None if rec["conf_high"] is None else float(np.exp(rec["conf_high"])))
        out.append(rec)
    return out


def threshold_table(fit: OrdinalFit) -> list[dict]:
    """clm's threshold coefficients: name ("1|2"), estimate, SE, z."""
    se = fit.se()
    return [{"name": name, "estimate": float(t), "se": float(se[j]), "z": float(t / se[j])}
            for j, (name, t) in enumerate(zip(fit.threshold_names, fit.theta))]


def _grid(fit: OrdinalFit, spec: str) -> list[tuple[str, np.ndarray]]:
    """For each level of ``spec``: the design rows of the reference grid (the other factors at
    every level combination, equally weighted; numeric terms at their mean), as emmeans."""
    design = fit.design
    if spec not in design.terms or design.levels[spec] is None:
        raise ValueError(f"emmeans: {spec!r} is not a factor term of the model")
    others = [t for t in design.terms if t != spec and design.levels[t] is not None]
    combos = pd.MultiIndex.from_product([design.levels[t] for t in others], names=others).to_frame(index=False) \
        if others else pd.DataFrame(index=[0])
    out = []
    for level in design.levels[spec]:
        grid = combos.copy()
        grid[spec] = level
        for t in design.terms:
            if design.levels[t] is None:
                grid[t] = fit.X_obs[:, design.columns.index(t)].mean()
        out.append((level, design.matrix(grid)))
    return out


def tukey_p(stat: float, n_means: int, df: float = np.inf) -> float:
    """Tukey-adjusted p of a pairwise z (or t) ratio among ``n_means`` means, as emmeans:
    ``ptukey(sqrt(2) * |stat|, n_means, df, lower.tail = FALSE)``; df = inf for z tests."""
    if n_means <= 2:
        tail = stats.norm.sf(abs(stat)) if np.isinf(df) else stats.t.sf(abs(stat), df)
        return float(min(1.0, 2 * tail))
    return float(min(1.0, stats.studentized_range.sf(np.sqrt(2) * abs(stat), n_means, df)))


def emmeans_table(fit: OrdinalFit, spec: str, vcov: np.ndarray | None = None) -> tuple[list[dict], list[dict]]:
    """``emmeans(m, ~ spec)`` (latent scale: x'beta - mean(theta)) and
    ``pairs(..., adjust = "tukey")``: estimate, SE, z ratio, Tukey p (studentized range, df =
    inf). Returns ``(means, contrasts)``."""
    V = fit.vcov if vcov is None else vcov
    J1 = len(fit.theta)
    rows = []
    for level, Xg in _grid(fit, spec):
        L = np.concatenate([np.full(J1, -1.0 / J1), Xg.mean(axis=0)])
        rows.append((level, L))
    psi = np.concatenate([fit.theta, fit.beta])
    means = []
    for level, L in rows:
        est, se = float(L @ psi), float(np.sqrt(L @ V @ L))
        means.append({"level": level, "emmean": est, "se": se,
                      "asymp_lcl": est - Z95 * se, "asymp_ucl": est + Z95 * se})
    k = len(rows)
    contrasts = []
    for i in range(k):
        for j in range(i + 1, k):
            L = rows[i][1] - rows[j][1]
            est, se = float(L @ psi), float(np.sqrt(L @ V @ L))
            zval = est / se
            p_adj = tukey_p(zval, k)
            contrasts.append({"contrast": f"{rows[i][0]} - {rows[j][0]}", "level1": rows[i][0],
                              "level2": rows[j][0], "estimate": est, "se": se, "z": zval,
                              "p_adj": p_adj, "adjust": "tukey"})
    return means, contrasts


def probabilities_table(fit: OrdinalFit, spec: str) -> list[dict]:
    """Predicted probability of each response level per level of ``spec`` (averaged over the
    reference grid of other factors), with delta-method SEs, as ``emmeans(m, ~ spec | rating,
    mode = "prob")``."""
    J1 = len(fit.theta)
    psi = np.concatenate([fit.theta, fit.beta])
    out = []
    for level, Xg in _grid(fit, spec):
        lin = Xg @ fit.beta                                  # (g,)
        eta = fit.theta[None, :] - lin[:, None]              # (g, J-1)
        F = special.expit(eta)
        f = F * (1 - F)
        cum = np.hstack([np.zeros((len(lin), 1)), F, np.ones((len(lin), 1))])
        dens = np.hstack([np.zeros((len(lin), 1)), f, np.zeros((len(lin), 1))])
        for r, resp in enumerate(fit.response_levels):
            prob = float((cum[:, r + 1] - cum[:, r]).mean())
            grad = np.zeros(len(psi))                        # d prob / d (theta, beta)
            if r < J1:
                grad[r] += dens[:, r + 1].mean()
            if r > 0:
                grad[r - 1] -= dens[:, r].mean()
            grad[J1:] = -((dens[:, r + 1] - dens[:, r])[:, None] * Xg).mean(axis=0)
            out.append({"level": level, "response": _fmt(resp), "prob": prob,
                        "se": float(np.sqrt(grad @ fit.vcov @ grad))})
    return out


def nominal_test(df: pd.DataFrame, response: str, terms: list[str], *, levels: dict | None = None,
                 response_levels: list | None = None, fit: OrdinalFit | None = None) -> list[dict]:
    """``ordinal::nominal_test(clm(response ~ terms))``: for each term, the likelihood-ratio test
    of the model with that term nominal (a separate effect per threshold: partial proportional
    odds) against the proportional-odds model. One record per term (and ``<none>``): ``df``,
    ``loglik``, ``aic``, ``lrt``, ``p``; a term whose nominal fit fails has None and a ``note``."""
    fit = fit or clm(df, response, terms, levels=levels, response_levels=response_levels)
    out = [{"term": "<none>", "df": None, "loglik": fit.loglik, "aic": fit.aic, "lrt": None, "p": None}]
    n_cuts = len(fit.theta)
    for term in terms:
        cols = [i for i, t in enumerate(fit.design.term_of) if t == term]
        keep = [i for i in range(fit.X.shape[1]) if i not in cols]
        N = np.hstack([np.ones((len(fit.y), 1)), fit.X[:, cols]])
        X = fit.X[:, keep]
        q = N.shape[1]
        # start from the PO fit moved onto the nominal parameters: the term's common effect
        # beta enters every threshold as -beta
        theta0 = np.zeros((n_cuts, q))
        theta0[:, 0] = fit.theta
        theta0[:, 1:] = -fit.beta[cols][None, :]
        start = np.concatenate([theta0.ravel(), fit.beta[keep]])
        extra = (n_cuts - 1) * len(cols)
        rec = {"term": term, "df": extra}
        try:
            psi, ll, _, H, _ = _newton(start, fit.y, X, N, np.zeros(len(fit.y)), n_cuts, fit.w)
        except OrdinalFitError as exc:
            rec.update(loglik=None, aic=None, lrt=None, p=None, note=f"nominal fit failed: {exc}")
            out.append(rec)
            continue
        lrt = max(0.0, 2 * (ll - fit.loglik))
        rec.update(loglik=ll, aic=-2 * ll + 2 * (fit.n_params + extra), lrt=lrt,
                   p=float(stats.chi2.sf(lrt, extra)))
        if np.max(np.abs(psi)) > BOUNDARY or np.linalg.cond(-H) > 1e10:
            # empty response cells within a level: some nominal effects run off to +-inf; the
            # likelihood still converges (to its supremum), so the LRT is reported, with a warning
            rec["warning"] = ("the nominal fit is at a boundary (some threshold effects are not "
                              "finite: response levels unobserved within a level of the term); "
                              "the LRT and its df are approximate")
        out.append(rec)
    return out


def not_estimable(formula: str, n: int, exc: OrdinalFitError) -> dict:
    """The report of a model that cannot be estimated: ``{"formula", "n", "estimable": False,
    "reason" (short: "separation", ...), "error" (the full message)}``."""
    return {"formula": formula, "n": int(n), "estimable": False, "reason": exc.reason,
            "error": f"not estimable: {exc.reason} ({exc})"}


def omnibus_test(fit: OrdinalFit) -> dict:
    """The likelihood-ratio test of every predictor at once, against the thresholds-only model,
    as ``anova(clm(y ~ 1), clm(y ~ x))``. The null model's maximum is closed-form: the
    thresholds reproduce the observed cumulative proportions, so l0 = sum n_j log(n_j / n)."""
    counts = np.bincount(fit.y, weights=fit.w, minlength=len(fit.response_levels))
    counts = counts[counts > 0]
    ll0 = float((counts * np.log(counts / counts.sum())).sum())
    df = len(fit.beta)
    lrt = max(0.0, 2 * (fit.loglik - ll0))
    return {"loglik_null": ll0, "lrt": lrt, "df": int(df), "p": float(stats.chi2.sf(lrt, df)),
            "significant": bool(stats.chi2.sf(lrt, df) < 0.05)}


def fit_report(df: pd.DataFrame, response: str, term: str, *, levels: list[str] | None = None,
               response_levels: list | None = None, ci: str = "profile",
               cluster: str | None = None, contrasts: str = "treatment") -> dict:
    """Everything the paper reports for ``clm(response ~ term)``: coefficients (with ``ci``, and
    odds ratios), thresholds, logLik, AIC, the omnibus LRT, emmeans and Tukey contrasts, nominal
    test, predicted probabilities; with ``cluster`` (a column, e.g. participant) also the
    clustered SEs, z, p, Wald CIs and contrasts. A model that cannot be estimated (one response
    level, one predictor level, separation, a singular Hessian, no convergence) gives
    :func:`not_estimable`'s dict; every other report has ``estimable: True``."""
    formula = f"{response} ~ {term}"
    if contrasts not in ("treatment", "poly"):
        raise ValueError(f"contrasts must be 'treatment' or 'poly', got {contrasts!r}")
    coding = contrasts
    lv = {term: levels} if levels is not None else None
    try:
        fit = clm(df, response, [term], levels=lv, response_levels=response_levels,
                  poly=(term,) if contrasts == "poly" else ())
        if fit.info["condition_hessian"] >= 1e10 or np.max(np.abs(fit.beta), initial=0) >= BOUNDARY:
            # a level whose responses all sit at one end: its effect runs off to +-inf; clm
            # "converges" there with a huge SE, which no test or CI can be read from
            big = [n for n, b in zip(fit.design.columns, fit.beta) if abs(b) >= BOUNDARY]
            raise OrdinalFitError(f"an estimate is effectively infinite ({', '.join(big) or 'ill-conditioned Hessian'}; "
                                  f"condition number {fit.info['condition_hessian']:.3g})", SEPARATION)
    except OrdinalFitError as exc:
        return not_estimable(formula, len(df), exc)
    means, contrasts = emmeans_table(fit, term)
    report = {
        "formula": formula, "estimable": True, "n": fit.n, "coding": coding,
        "reference": fit.design.levels[term][0] if coding == "treatment" else None,
        "levels": fit.design.levels[term], "response_levels": [_fmt(v) for v in fit.response_levels],
        "coefficients": coefficient_table(fit, ci=ci), "thresholds": threshold_table(fit),
        "loglik": fit.loglik, "aic": fit.aic, "n_params": fit.n_params,
        "omnibus": omnibus_test(fit),
        "converged": True, "iterations": fit.info["iterations"],
        "max_abs_gradient": fit.info["max_abs_gradient"],
        "condition_hessian": fit.info["condition_hessian"],
        "warning": None,
        "emmeans": means, "contrasts": contrasts,
        "nominal_test": nominal_test(df, response, [term], fit=fit),
        "probabilities": probabilities_table(fit, term),
    }
    if cluster is not None:
        V = fit.cluster_vcov(df[cluster].to_numpy())
        c_means, c_contrasts = emmeans_table(fit, term, vcov=V)
        report["n_participants"] = int(df[cluster].nunique())
        g = int(df[cluster].nunique())
        report["clustered"] = {"cluster": cluster, "n_clusters": g,
                               "adjustment": "G/(G-1)",
                               "warning": None if g >= MIN_CLUSTERS else
                               f"only {g} clusters (fewer than {MIN_CLUSTERS}): the clustered SEs "
                               "rest on too few clusters to be trusted",
                               "coefficients": coefficient_table(fit, vcov=V),
                               "emmeans": c_means, "contrasts": c_contrasts}
    return report
