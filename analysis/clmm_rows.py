"""The data and per-observation quantities shared by the cumulative link mixed models
(:mod:`analysis.clmm`: one grouping factor, Laplace or adaptive quadrature;
:mod:`analysis.clmm_crossed`: two crossed grouping factors, Laplace).

Each observation i with response code y_i contributes ``log P_i``, the log probability of its
cell ``F(up_i - shift_i) - F(lo_i - shift_i)`` with ``up_i = theta_{y_i} - x_i' beta`` (+inf for
the top level), ``lo_i = theta_{y_i - 1} - x_i' beta`` (-inf for the bottom level) and
``shift_i`` the sum of the observation's random effects. :func:`cells` gives log P and its
derivatives in a common shift of up and lo (``G1 .. G3``) and in each of them alone (what the
thresholds move), which the likelihoods' analytic gradients are built from.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import sparse, special

from .ordinal import Design, _response_codes, check_columns, make_design


def _logistic(u: np.ndarray, l: np.ndarray):
    """Cell probability P = F(u) - F(l), accurate in both tails, and the logistic density f
    with its first two derivatives at u and at l (0 at +-inf): (P, (f, f', f'') at u, at l)."""
    Fu, Fl = special.expit(u), special.expit(l)
    Su, Sl = special.expit(-u), special.expit(-l)          # 1 - F, without cancellation
    P = np.where(l > 0, Sl - Su, Fu - Fl)
    fu, fl = Fu * Su, Fl * Sl
    return P, (fu, fu * (Su - Fu), fu * (1 - 6 * Fu * Su)), (fl, fl * (Sl - Fl), fl * (1 - 6 * Fl * Sl))


@dataclass
class ClmmData:
    """A mixed ordinal model's data, fixed across likelihood evaluations."""

    y: np.ndarray              # (n,) response codes 0..J-1
    X: np.ndarray              # (n, p) treatment-coded fixed effects
    groups: list[str]          # the grouping factors' column names
    codes: list[np.ndarray]    # per factor: (n,) level codes 0..G-1
    n_levels: list[int]        # per factor: G
    S: list[sparse.csr_matrix]  # per factor: (G, n) indicator, S @ v sums rows by level
    n_cuts: int
    T_up: np.ndarray           # (n, J-1) one-hot of the row's upper threshold (none for the top)
    T_lo: np.ndarray           # (n, J-1) one-hot of the row's lower threshold (none for the bottom)

    @property
    def n_fixed(self) -> int:
        return self.n_cuts + self.X.shape[1]


def clmm_data(df: pd.DataFrame, response: str, terms: list[str], groups: list[str], levels,
              response_levels) -> tuple[ClmmData, Design, list]:
    """The model's data from a tidy frame; ``(data, design, observed response levels)``."""
    check_columns(df, [response, *terms, *groups], "mixed ordinal model")
    y, observed = _response_codes(df[response], response_levels)
    design = make_design(df, terms, levels)
    X = design.matrix(df)
    n, J1 = len(y), len(observed) - 1
    codes, n_levels, S = [], [], []
    for g in groups:
        c, uniq = pd.factorize(df[g].astype(str), sort=True)
        codes.append(c)
        n_levels.append(len(uniq))
        S.append(sparse.csr_matrix((np.ones(n), (c, np.arange(n))), shape=(len(uniq), n)))
    T_up = np.zeros((n, J1))
    T_lo = np.zeros((n, J1))
    T_up[np.flatnonzero(y < J1), y[y < J1]] = 1.0
    T_lo[np.flatnonzero(y > 0), y[y > 0] - 1] = 1.0
    return ClmmData(y, X, list(groups), codes, n_levels, S, J1, T_up, T_lo), design, observed


def cells(d: ClmmData, psi: np.ndarray, shift: np.ndarray, order: int) -> dict:
    """Per-observation log P and its derivatives at ``shift`` ((n,) or (n, K): every row at K
    values). ``psi`` starts with (theta, beta). Keys: ``logP``; ``G1``, ``G2`` (first and second
    derivatives of log P in a common shift of up and lo); ``fu``, ``fl`` (d log P / d up and
    -d log P / d lo); with ``order >= 3`` also ``G3`` and ``du1, dl1, du2, dl2`` (G1 and G2
    differentiated in up alone and in lo alone)."""
    theta, beta = psi[:d.n_cuts], psi[d.n_cuts:d.n_fixed]
    lin = d.X @ beta
    top, bottom = d.y == d.n_cuts, d.y == 0
    up = np.where(top, np.inf, theta[np.minimum(d.y, d.n_cuts - 1)] - lin)
    lo = np.where(bottom, -np.inf, theta[np.maximum(d.y - 1, 0)] - lin)
    if shift.ndim == 2:                                    # (n, K): rows at every node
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
    return out


def fixed_partials(d: ClmmData, r: dict, key: str, up: str, lo: str) -> np.ndarray:
    """(n, J-1 + p): the derivative of the per-row quantity ``r[key]`` in (theta, beta) at fixed
    random effects, from its derivatives in up alone (``r[up]``) and lo alone (``r[lo]``)
    (beta moves both: minus their sum times x)."""
    common = r[up] + r[lo]
    return np.hstack([d.T_up * r[up][:, None] + d.T_lo * r[lo][:, None], -d.X * common[:, None]])


def valid(d: ClmmData, psi: np.ndarray) -> bool:
    """The parameters are finite and the thresholds increasing."""
    return bool(np.all(np.isfinite(psi)) and np.all(np.diff(psi[:d.n_cuts]) > 0))
