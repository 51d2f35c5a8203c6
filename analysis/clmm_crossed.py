"""The Laplace log-likelihood of a cumulative link mixed model with two crossed random
intercepts, as ``ordinal::clmm(y ~ x + (1 | g1) + (1 | g2), link = "logit")`` (clmm allows
nAGQ > 1 only for a single grouping factor, so crossed effects are Laplace there and here)::

    logit P(Y_i <= j) = theta_j - x_i' beta - s1 v1[g1_i] - s2 v2[g2_i],   v ~ N(0, I)

With h(v) = sum_i log P_i(v) - |v|^2 / 2 over all G1 + G2 random effects jointly, the Laplace
log-likelihood is ``h(v^) - log det(-H) / 2`` at the joint conditional mode v^, H the Hessian
of h there (the constants cancel). h is concave (the logistic cell probabilities are
log-concave in the shift), so Newton's steps with a backtracking line search on h cannot cycle
and reach the unique mode.

-H = I + Z' W Z (Z scaled by s1, s2; W = -d^2 log P / d shift^2 per row) has a diagonal block A
for the large factor (participants, up to thousands), a diagonal block C for the small one
(items, animations: 5-54), and a dense off-diagonal block B = s1 s2 Z1' W Z2. Every solve and
the log-determinant eliminate A and work on the small Schur complement ``C - B' A^-1 B``
(Cholesky), so the cost is O(n + G1 G2^2), not O((G1 + G2)^3).

The gradient in psi = (theta, beta, log s1, log s2) is analytic: the envelope theorem for h
(its v-gradient is 0 at the mode) and, for the log-determinant, ``tr((-H)^-1 d(-H))`` with the
mode's own movement ``dv^/dpsi = (-H)^-1 d grad_v h / dpsi`` (implicit differentiation). No
Python library fits these models (statsmodels has no cumulative link mixed model), so it is
written here on NumPy/SciPy, sharing the per-row algebra with the one-factor model
(:mod:`analysis.clmm_rows`).
"""
from __future__ import annotations

import numpy as np
from scipy import linalg, sparse

from .clmm_rows import ClmmData, cells, fixed_partials, valid
from .ordinal import OrdinalFitError

MODE_TOL = 1e-10      # Newton's steps for the modes stop when no component moves more than this
MODE_ITER = 100
ARMIJO = 1e-4         # sufficient increase of h along a Newton step


class _System:
    """-H at the current modes, in blocks (large factor a, small factor b), with its solves.
    B is sparse (a participant meets a few of the animations), so B' A^-1 B costs the sum over
    participants of their animations squared."""

    def __init__(self, lik: "CrossedLaplace", w: np.ndarray, s: np.ndarray):
        sa, sb = s[lik.a], s[lik.b]
        self.A = 1.0 + sa * sa * np.bincount(lik.ca, w, lik.Ga)                 # (Ga,)
        B = sparse.csr_matrix((sa * sb * np.bincount(lik.cell_of_row, w, len(lik.cell_a)),
                               (lik.cell_a, lik.cell_b)), shape=(lik.Ga, lik.Gb))
        C = np.diag(1.0 + sb * sb * np.bincount(lik.cb, w, lik.Gb))
        self.AinvB = sparse.diags(1.0 / self.A) @ B                             # (Ga, Gb) sparse
        try:
            self.chol = linalg.cho_factor(C - (B.T @ self.AinvB).toarray(), lower=True)
        except linalg.LinAlgError as exc:     # -H is positive definite in exact arithmetic
            raise OrdinalFitError("mixed ordinal model: the random effects' Hessian is not positive "
                                  "definite (numerically)") from exc

    def solve(self, ra: np.ndarray, rb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(-H)^-1 [ra; rb] by block elimination; ra (Ga,) or (Ga, P), rb (Gb,) or (Gb, P)."""
        xb = linalg.cho_solve(self.chol, rb - self.AinvB.T @ ra)
        A = self.A if ra.ndim == 1 else self.A[:, None]
        return ra / A - self.AinvB @ xb, xb

    def logdet(self) -> float:
        return float(np.sum(np.log(self.A)) + 2 * np.sum(np.log(np.diag(self.chol[0]))))

    def inverse_parts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Of M = (-H)^-1: diag(M_aa) (Ga,), M_bb (Gb, Gb), M_ab (Ga, Gb)."""
        Mbb = linalg.cho_solve(self.chol, np.eye(self.AinvB.shape[1]))
        Mab = -(self.AinvB @ Mbb)
        Maa = 1.0 / self.A - np.asarray(self.AinvB.multiply(Mab).sum(axis=1)).ravel()
        return Maa, Mbb, Mab


class CrossedLaplace:
    """The negative Laplace log-likelihood and its gradient in psi = (theta, beta, log s_1,
    log s_2) (the SDs in ``data.groups`` order), with the joint conditional modes kept between
    calls as warm starts. ``zero[k]`` fixes SD k at exactly 0 (a singular fit's boundary): its
    effects are then 0 and its gradient component is 0."""

    n_sd = 2

    def __init__(self, data: ClmmData):
        if len(data.groups) != 2:
            raise ValueError(f"crossed random intercepts need two grouping factors, got {data.groups}")
        self.d = data
        # a: the factor with more levels (its Hessian block stays diagonal), b: the other
        self.a, self.b = (0, 1) if data.n_levels[0] >= data.n_levels[1] else (1, 0)
        self.ca, self.cb = data.codes[self.a], data.codes[self.b]
        self.Ga, self.Gb = data.n_levels[self.a], data.n_levels[self.b]
        # the non-empty (a, b) cells of B, and each row's cell
        cells_ab, self.cell_of_row = np.unique(self.ca * self.Gb + self.cb, return_inverse=True)
        self.cell_a, self.cell_b = cells_ab // self.Gb, cells_ab % self.Gb
        self.va, self.vb = np.zeros(self.Ga), np.zeros(self.Gb)
        self.zero = np.zeros(2, dtype=bool)

    def sds(self, psi: np.ndarray) -> np.ndarray:
        return np.where(self.zero, 0.0, np.exp(psi[-2:]))

    def _shift(self, s: np.ndarray, va: np.ndarray, vb: np.ndarray) -> np.ndarray:
        return s[self.a] * va[self.ca] + s[self.b] * vb[self.cb]

    def _h(self, psi, s, va, vb, order: int):
        r = cells(self.d, psi, self._shift(s, va, vb), order)
        return float(r["logP"].sum() - 0.5 * (va @ va + vb @ vb)), r

    def _grad_v(self, r: dict, s: np.ndarray, va, vb):
        return (-s[self.a] * np.bincount(self.ca, r["G1"], self.Ga) - va,
                -s[self.b] * np.bincount(self.cb, r["G1"], self.Gb) - vb)

    def modes(self, psi: np.ndarray):
        """The joint conditional modes by Newton's steps on h with backtracking (Armijo) line
        search, from the last call's modes. Returns (h, rows, system) at the mode.
        Hand-written: scipy's optimisers do not exploit the block structure of -H, and at 2,000
        participants a dense (G1 + G2)-square Hessian per step would dominate the fit."""
        s = self.sds(psi)
        va, vb = self.va * (s[self.a] > 0), self.vb * (s[self.b] > 0)
        h, r = self._h(psi, s, va, vb, order=2)
        for _ in range(MODE_ITER):
            ga, gb = self._grad_v(r, s, va, vb)
            system = _System(self, -r["G2"], s)
            da, db = system.solve(ga, gb)                  # ascent: -H is positive definite
            slope = float(ga @ da + gb @ db)
            t = 1.0
            while True:
                h_new, r_new = self._h(psi, s, va + t * da, vb + t * db, order=2)
                if h_new >= h + ARMIJO * t * slope or t < 1e-12:
                    break
                t *= 0.5
            moved = t * max(np.max(np.abs(da), initial=0.0), np.max(np.abs(db), initial=0.0))
            if not np.isfinite(h_new):
                raise OrdinalFitError("the conditional modes of the random effects did not converge")
            if h_new >= h:                # else rounding: the current point is the mode
                va, vb, h, r = va + t * da, vb + t * db, h_new, r_new
            if moved < MODE_TOL or h_new < h:
                break
        else:
            raise OrdinalFitError("the conditional modes of the random effects did not converge")
        self.va, self.vb = va, vb
        return s, va, vb

    def value_grad(self, psi: np.ndarray, grad: bool = True):
        """(-loglik, -gradient) at psi; +inf when a cell probability is zero."""
        d = self.d
        with np.errstate(all="ignore"):
            if not valid(d, psi):
                return (np.inf, np.zeros_like(psi)) if grad else np.inf
            s, va, vb = self.modes(psi)
            h, r = self._h(psi, s, va, vb, order=3)
            system = _System(self, -r["G2"], s)
            ll = h - 0.5 * system.logdet()
            if not np.isfinite(ll):
                return (np.inf, np.zeros_like(psi)) if grad else np.inf
            if not grad:
                return -ll
            a, b, ca, cb = self.a, self.b, self.ca, self.cb
            sa, sb = s[a], s[b]
            nf = d.n_fixed
            # the per-row movement of G1 and G2 at fixed v, in (theta, beta, log s_a, log s_b)
            ea, eb = sa * va[ca], sb * vb[cb]              # (n,) each factor's part of the shift
            dG1 = np.hstack([fixed_partials(d, r, "G1", "du1", "dl1"),
                             -(r["G2"] * ea)[:, None], -(r["G2"] * eb)[:, None]])
            dG2 = np.hstack([fixed_partials(d, r, "G2", "du2", "dl2"),
                             -(r["G3"] * ea)[:, None], -(r["G3"] * eb)[:, None]])
            # d grad_v h / d psi, then how the modes move: dv = (-H)^-1 d grad_v h / d psi
            Ja = -sa * (d.S[a] @ dG1)
            Jb = -sb * (d.S[b] @ dG1)
            Ja[:, nf] -= sa * np.bincount(ca, r["G1"], self.Ga)
            Jb[:, nf + 1] -= sb * np.bincount(cb, r["G1"], self.Gb)
            dva, dvb = system.solve(Ja, Jb)
            dshift = sa * dva[ca] + sb * dvb[cb]           # (n, P)
            dw = -(dG2 - r["G3"][:, None] * dshift)        # W = -G2, moved with the modes
            Maa, Mbb, Mab = system.inverse_parts()
            q = sa * sa * Maa[ca] + sb * sb * Mbb[cb, cb] + 2 * sa * sb * Mab[ca, cb]
            dlogdet = dw.T @ q
            dlogdet[nf] += 2 * (self.Ga - Maa.sum())        # the scaling of Z by s_a, s_b
            dlogdet[nf + 1] += 2 * (self.Gb - np.trace(Mbb))
            dh = np.concatenate([d.T_up.T @ r["fu"] - d.T_lo.T @ r["fl"], -(d.X.T @ r["G1"]),
                                 [-(r["G1"] @ ea), -(r["G1"] @ eb)]])
            g = dh - 0.5 * dlogdet
            # back to the caller's order of the SDs; a fixed-at-zero SD has no gradient
            g_sd = np.empty(2)
            g_sd[a], g_sd[b] = g[nf], g[nf + 1]
            g = np.concatenate([g[:nf], np.where(self.zero, 0.0, g_sd)])
        return -ll, -g
