"""One-way repeated-measures ANOVA, as ``rstatix::anova_test(dv, wid, within)`` followed by
``get_anova_table(correction = "auto")``.

Sums of squares, F, generalised eta squared (Olejnik & Algina 2003; for a one-way within design
ges = SS_effect / (SS_effect + SS_subjects + SS_error), as car/rstatix), Mauchly's test (as R's
``mauchly.test``) and the Greenhouse-Geisser epsilon. ``correction="auto"`` applies the GG
correction to the degrees of freedom and p when Mauchly's p <= .05, as rstatix does. Written on
numpy (the same numbers as ``pingouin.rm_anova``/``pingouin.sphericity``, which the tests check)
so that the power simulation can run thousands of them (scipy.special for the tails: fast).
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import special

ALPHA = 0.05
ZERO_VARIANCE = "zero variance"
ZERO_RESIDUAL = "zero residual variance"
SINGULAR_COV = "singular covariance"
RESULT_KEYS = ("df1", "df2", "SS_effect", "SS_subjects", "SS_error", "F", "p", "ges", "gg_epsilon",
               "gg_df1", "gg_df2", "gg_p", "W", "mauchly_chi2", "mauchly_df", "mauchly_p",
               "df1_used", "df2_used", "p_used")


def not_estimable(n: int, k: int, reason: str, detail: str) -> dict:
    """An ANOVA that cannot be computed: ``estimable`` False, the ``reason`` ("zero
    variance"), and every statistic None, so the report can say so and go on."""
    out = {"n": int(n), "k": int(k), "estimable": False, "reason": reason,
           "error": f"not estimable: {reason} ({detail})", **{key: None for key in RESULT_KEYS}}
    out.update(sphericity_violated=False, correction="none", significant=False)
    return out


def complete_cases(df: pd.DataFrame, dv: str, within: str, subject: str,
                   levels: tuple[str, ...] | None = None) -> tuple[pd.DataFrame, list[dict]]:
    """Pivot the long ``df`` to one row per subject and one column per level of ``within``,
    keeping complete cases only. Returns ``(wide, dropped)``; ``dropped`` names each subject left
    out and why (a missing level or a missing value)."""
    for col in (dv, within, subject):
        if col not in df.columns:
            raise ValueError(f"repeated-measures ANOVA: no column {col!r}")
    if df.duplicated([subject, within]).any():
        dup = df.loc[df.duplicated([subject, within], keep=False), [subject, within]]
        raise ValueError(f"repeated-measures ANOVA: more than one {dv!r} value per "
                         f"{subject}/{within} (aggregate first): {dup.head(3).to_dict('records')}")
    if levels is None:
        levels = tuple(str(x) for x in pd.unique(df[within]))
        if isinstance(df[within].dtype, pd.CategoricalDtype):
            levels = tuple(str(x) for x in df[within].cat.categories)
    wide = df.assign(**{within: df[within].astype(str), subject: df[subject].astype(str)}) \
        .pivot(index=subject, columns=within, values=dv).reindex(columns=list(levels))
    dropped = []
    for sid, row in wide.iterrows():
        gaps = [lvl for lvl in levels if pd.isna(row[lvl])]
        if gaps:
            dropped.append({"participant": sid, "reason": f"no {dv} value for {within} level(s) "
                            f"{gaps}: the repeated-measures ANOVA needs complete cases"})
    return wide.dropna(), dropped


def rm_anova_matrix(x: np.ndarray) -> dict:
    """The one-way repeated-measures ANOVA of ``x`` (n subjects, k levels), complete cases.

    Returns a dict: ``n, k, df1, df2, SS_effect, SS_subjects, SS_error, F, p, ges``, Mauchly's
    ``W, mauchly_chi2, mauchly_df, mauchly_p`` (None when k = 2: sphericity holds trivially),
    ``sphericity_violated``, ``gg_epsilon``, ``gg_df1, gg_df2, gg_p`` and ``df1_used, df2_used,
    p_used, correction`` (the values ``get_anova_table(correction="auto")`` reports).
    """
    x = np.asarray(x, dtype=float)
    n, k = x.shape
    if k < 2:
        raise ValueError(f"repeated-measures ANOVA needs at least 2 levels, got {k}")
    if n < 3:
        raise ValueError(f"repeated-measures ANOVA needs at least 3 complete participants, got {n}")
    if not np.isfinite(x).all():
        raise ValueError("repeated-measures ANOVA: the matrix holds a missing or infinite value")
    grand = x.mean()
    ss_effect = n * ((x.mean(axis=0) - grand) ** 2).sum()
    ss_subjects = k * ((x.mean(axis=1) - grand) ** 2).sum()
    ss_error = ((x - grand) ** 2).sum() - ss_effect - ss_subjects
    df1, df2 = k - 1, (k - 1) * (n - 1)
    ss_total = ss_effect + ss_subjects + ss_error
    # rounding leaves ~1e-16 of "error" in data with none: compare with the data's scale
    tiny = 1e-12 * max(1.0, float(np.abs(x).max()) ** 2) * x.size
    if ss_total <= tiny:
        return not_estimable(n, k, ZERO_VARIANCE, "every value is identical")
    if ss_error <= tiny:
        return not_estimable(n, k, ZERO_RESIDUAL, "each participant's values differ between levels "
                                                  "by the same amounts: F is infinite")
    f = (ss_effect / df1) / (ss_error / df2)
    p = float(special.fdtrc(df1, df2, f))
    ges = ss_effect / (ss_effect + ss_subjects + ss_error)
    # Sphericity on the orthonormal contrasts (Helmert basis, any orthonormal basis gives the same)
    contrasts = np.linalg.qr(np.vstack([np.ones(k), np.eye(k)[:-1]]).T)[0][:, 1:]
    t = contrasts.T @ np.cov(x, rowvar=False) @ contrasts          # (k-1, k-1)
    pdim = k - 1
    eps = float(np.trace(t) ** 2 / (pdim * np.trace(t @ t))) if np.trace(t) > 0 else 1.0
    out = {"n": int(n), "k": int(k), "df1": float(df1), "df2": float(df2),
           "SS_effect": float(ss_effect), "SS_subjects": float(ss_subjects),
           "SS_error": float(ss_error), "F": float(f), "p": p, "ges": float(ges),
           "gg_epsilon": eps, "gg_df1": df1 * eps, "gg_df2": df2 * eps,
           "gg_p": float(special.fdtrc(df1 * eps, df2 * eps, f))}
    w = float(np.linalg.det(t) / (np.trace(t) / pdim) ** pdim) if k > 2 and n > pdim else None
    if w is not None and not w > 1e-12:
        # the level differences lie on a line (rank-deficient covariance): Mauchly's W = 0
        out.update(W=None, mauchly_chi2=None, mauchly_df=None, mauchly_p=None,
                   mauchly_estimable=False, mauchly_reason=SINGULAR_COV)
    elif w is not None:
        # R's stats:::mauchly.test.SSD (also car's): chi-square with its second-order term w2;
        # R has the number of conditions k (not k - 1) in one term of w2, and so do we
        rho = 1 - (2 * pdim ** 2 + pdim + 2) / (6 * pdim * (n - 1))
        w2 = ((pdim + 2) * (pdim - 1) * (pdim - 2) * (2 * pdim ** 3 + 6 * pdim ** 2 + 3 * k + 2)
              / (288 * ((n - 1) * pdim * rho) ** 2))
        chi2 = -(n - 1) * rho * np.log(w)
        mdf = pdim * (pdim + 1) / 2 - 1
        pr1, pr2 = special.chdtrc(mdf, chi2), special.chdtrc(mdf + 4, chi2)
        out.update(W=w, mauchly_chi2=float(chi2), mauchly_df=float(mdf),
                   mauchly_p=float(pr1 + w2 * (pr2 - pr1)))
    else:
        out.update(W=None, mauchly_chi2=None, mauchly_df=None, mauchly_p=None)
    out["estimable"] = True
    # a singular covariance is the extreme of non-sphericity (R: W = 0, p = 0): correct it
    violated = (out["mauchly_p"] is not None and out["mauchly_p"] <= ALPHA) or \
        out.get("mauchly_estimable") is False
    out["sphericity_violated"] = bool(violated)
    out["correction"] = "GG" if violated else "none"
    out["df1_used"] = out["gg_df1"] if violated else out["df1"]
    out["df2_used"] = out["gg_df2"] if violated else out["df2"]
    out["p_used"] = out["gg_p"] if violated else out["p"]
    out["significant"] = bool(out["p_used"] < ALPHA)
    return out


def rm_anova(df: pd.DataFrame, dv: str, within: str, subject: str = "participant",
             levels: tuple[str, ...] | None = None) -> dict:
    """One-way repeated-measures ANOVA of long ``df`` (one ``dv`` value per subject and level).

    R: ``anova_test(df, dv = dv, wid = subject, within = within) %>%
    get_anova_table(correction = "auto")``. Subjects without a value in every level are dropped
    and listed under ``dropped``; the other keys are those of :func:`rm_anova_matrix`.
    """
    wide, dropped = complete_cases(df, dv, within, subject, levels)
    result = rm_anova_matrix(wide.to_numpy())
    result["levels"] = [str(c) for c in wide.columns]
    result["dropped"] = dropped
    return result
