"""Two-way repeated-measures ANOVA (v_cond x a_cond) on each participant's cell means, as
``rstatix::anova_test(data, dv, wid = participant, within = c(v_cond, a_cond))`` followed by
``get_anova_table(correction = "auto")``.

rstatix calls ``car::Anova(lm(wide ~ 1), idata, idesign = ~ v_cond * a_cond, type = 3)``: each
effect is tested on the participants' scores on that effect's orthonormal contrasts (the
Kronecker product of the factors' Helmert contrasts and normalised unit vectors), so for
effect e with contrast matrix C_e (cells x df_e) and Y_e = X C_e:

    SS_e = n |mean(Y_e)|^2,  SS_error(e) = trace of Y_e's centred cross-product,
    F = (SS_e / df_e) / (SS_error(e) / (df_e (n - 1)))

ges = SS_e / (SS_e + SS_subjects + the sum of every effect's error SS) (rstatix: the sum of the
unique SSd, the intercept's included). Mauchly's test, the Greenhouse-Geisser and Huynh-Feldt
epsilons per effect are car's (``mauchly`` with the number of cells in the second-order term);
"auto" applies GG to an effect whose Mauchly p <= .05.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import special

ALPHA = 0.05


def _helmert(k: int) -> np.ndarray:
    """(k, k-1) orthonormal contrasts (any orthonormal basis gives the same tests)."""
    return np.linalg.qr(np.vstack([np.ones(k), np.eye(k)[:-1]]).T)[0][:, 1:]


def _mauchly(S: np.ndarray, n_cells: int, df: int) -> tuple[float, float]:
    """car's ``mauchly(SSD, P, df)`` on the effect's covariance S (df = n - 1)."""
    pp = S.shape[0]
    logw = np.log(np.linalg.det(S)) - pp * np.log(np.trace(S) / pp)
    rho = 1 - (2 * pp ** 2 + pp + 2) / (6 * pp * df)
    w2 = ((pp + 2) * (pp - 1) * (pp - 2) * (2 * pp ** 3 + 6 * pp ** 2 + 3 * n_cells + 2)
          / (288 * (df * pp * rho) ** 2))
    z = -df * rho * logw
    f = pp * (pp + 1) / 2 - 1
    pr1, pr2 = special.chdtrc(f, z), special.chdtrc(f + 4, z)
    return float(np.exp(logw)), float(pr1 + w2 * (pr2 - pr1))


def rm_anova2_matrix(x: np.ndarray, levels_a: list[str], levels_b: list[str],
                     names: tuple[str, str] = ("A", "B")) -> list[dict]:
    """The two-way within-subject ANOVA of ``x`` (n subjects, cells in A-major order: a1b1,
    a1b2, ...). One record per effect (A, B, A:B): ``effect, DFn, DFd, SSn, SSd, F, p, ges``,
    ``mauchly_W, mauchly_p`` (None for a 1-df effect), ``gg_epsilon, gg_df1, gg_df2, gg_p,
    hf_epsilon``, and what ``correction = "auto"`` reports: ``correction, df1_used, df2_used,
    p_used, significant``."""
    x = np.asarray(x, dtype=float)
    n, cells = x.shape
    ka, kb = len(levels_a), len(levels_b)
    if cells != ka * kb:
        raise ValueError(f"two-way ANOVA: {cells} columns for {ka} x {kb} cells")
    if n < 3:
        raise ValueError(f"two-way ANOVA: {n} complete participant(s); needs at least 3")
    ua, ub = np.ones((ka, 1)) / np.sqrt(ka), np.ones((kb, 1)) / np.sqrt(kb)
    effects = [(names[0], np.kron(_helmert(ka), ub)), (names[1], np.kron(ua, _helmert(kb))),
               (f"{names[0]}:{names[1]}", np.kron(_helmert(ka), _helmert(kb)))]
    y0 = x @ np.kron(ua, ub)[:, 0]
    ss_subjects = float(((y0 - y0.mean()) ** 2).sum())
    parts = []
    for name, C in effects:
        Y = x @ C
        centred = Y - Y.mean(axis=0)
        parts.append((name, C.shape[1], float(n * (Y.mean(axis=0) ** 2).sum()),
                      float((centred ** 2).sum()), centred.T @ centred / (n - 1)))
    total_error = ss_subjects + sum(p[3] for p in parts)
    out = []
    for name, df_e, ss, sse, S in parts:
        df1, df2 = float(df_e), float(df_e * (n - 1))
        f = (ss / df1) / (sse / df2) if sse > 0 else None
        rec = {"effect": name, "DFn": df1, "DFd": df2, "SSn": ss, "SSd": sse, "F": f,
               "p": float(special.fdtrc(df1, df2, f)) if f is not None else None,
               "ges": ss / (ss + total_error) if ss + total_error > 0 else None}
        tr = np.trace(S)
        gg = float(tr ** 2 / (df_e * np.trace(S @ S))) if tr > 0 else None
        rec["gg_epsilon"] = gg
        rec["hf_epsilon"] = (float((n * df_e * gg - 2) / (df_e * (n - 1 - df_e * gg)))
                             if gg is not None else None)
        if gg is not None and f is not None:
            rec.update(gg_df1=df1 * gg, gg_df2=df2 * gg, gg_p=float(special.fdtrc(df1 * gg, df2 * gg, f)))
        else:
            rec.update(gg_df1=None, gg_df2=None, gg_p=None)
        if df_e > 1 and n - 1 >= df_e and np.linalg.det(S) > 0:
            rec["mauchly_W"], rec["mauchly_p"] = _mauchly(S, cells, n - 1)
        else:
            rec["mauchly_W"] = rec["mauchly_p"] = None
        violated = rec["mauchly_p"] is not None and rec["mauchly_p"] <= ALPHA
        rec["correction"] = "GG" if violated else "none"
        rec["df1_used"] = rec["gg_df1"] if violated else df1
        rec["df2_used"] = rec["gg_df2"] if violated else df2
        rec["p_used"] = rec["gg_p"] if violated else rec["p"]
        rec["significant"] = bool(rec["p_used"] is not None and rec["p_used"] < ALPHA)
        out.append(rec)
    return out


def cell_means(ratings: pd.DataFrame, dv: str, a: str, b: str, levels_a: list[str],
               levels_b: list[str]) -> tuple[pd.DataFrame, list[dict]]:
    """Each participant's mean ``dv`` per (a, b) cell, wide (columns ``a_level:b_level``,
    A-major), complete cases only, and the participants dropped for an empty cell."""
    cols = [f"{la}:{lb}" for la in levels_a for lb in levels_b]
    key = ratings[a].astype(str) + ":" + ratings[b].astype(str)
    wide = ratings.assign(_cell=key, participant=ratings["participant"].astype(str)) \
        .pivot_table(index="participant", columns="_cell", values=dv, aggfunc="mean", observed=True) \
        .reindex(columns=cols)
    dropped = []
    for pid, row in wide.iterrows():
        gaps = [c for c in cols if pd.isna(row[c])]
        if gaps:
            dropped.append({"participant": str(pid), "rating": dv,
                            "reason": f"no {dv} rating in cell(s) {gaps}: the two-way "
                                      "repeated-measures ANOVA needs every cell"})
    return wide.dropna(), dropped


def rm_anova2(ratings: pd.DataFrame, dv: str, a: str = "v_cond", b: str = "a_cond", *,
              levels_a: list[str], levels_b: list[str]) -> dict:
    """The two-way RM ANOVA of ``dv`` on each participant's cell means (complete cases).

    R: ``anova_test(cell_means, dv = dv, wid = participant, within = c(a, b)) %>%
    get_anova_table(correction = "auto")``. Returns ``{"rating", "n", "effects", "dropped"}``;
    a model that cannot be estimated gives ``{"rating", "error", "dropped"}`` instead.
    """
    wide, dropped = cell_means(ratings, dv, a, b, levels_a, levels_b)
    x = wide.to_numpy(dtype=float)
    try:
        if len(x) >= 3 and np.ptp(x) == 0:
            raise ValueError("not estimable: zero variance (every cell mean is the same)")
        effects = rm_anova2_matrix(x, levels_a, levels_b, names=(a, b))
    except ValueError as exc:
        msg = str(exc)
        return {"rating": dv, "n": int(len(x)), "error": msg if msg.startswith("not estimable")
                else f"not estimable: {msg}", "dropped": dropped}
    return {"rating": dv, "n": int(len(x)), "effects": effects, "dropped": dropped}
