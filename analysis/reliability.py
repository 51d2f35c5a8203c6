"""Cronbach's alpha per Godspeed scale, as ``psych::alpha(items)$total$raw_alpha``, with the
Feldt (1987) 95 % confidence interval (psych's "Feldt" confidence boundaries; pingouin's
``cronbach_alpha`` interval, which pingouin rounds to 3 decimals, so we compute it here at full
precision from the same F-distribution formula)."""
from __future__ import annotations

import pandas as pd
import pingouin as pg
from scipy import stats

THRESHOLD = 0.7   # the paper: alpha > 0.7 permits collapsing a scale's items
ZERO_VARIANCE = "zero variance"


class NotEstimable(ValueError):
    """Alpha cannot be computed from these responses; ``reason`` is the short cause."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"not estimable: {reason} ({detail})")
        self.reason = reason


def cronbach_alpha(items: pd.DataFrame, ci: float = 0.95) -> dict:
    """Alpha of ``items`` (rows = responses, columns = items) from the pairwise-complete
    covariances, as ``psych::alpha`` (its default ``use = "pairwise"``) and pingouin's default:
    ``alpha``, ``conf_low``, ``conf_high``, ``n`` (responses with any item answered),
    ``n_complete``, ``n_incomplete``, ``k``, and a ``missing_note`` when some responses are
    incomplete. The Feldt interval uses n, as psych and pingouin do."""
    items = items.dropna(how="all")
    n, k = items.shape
    if k < 2:
        raise ValueError(f"Cronbach's alpha needs at least 2 items, got {k}")
    n_complete = int(len(items.dropna()))
    if n < 3:
        raise ValueError(f"Cronbach's alpha needs at least 3 responses, got {n}")
    cov = items.astype(float).cov()
    if cov.isna().to_numpy().any():
        raise NotEstimable("too few responses", "some pair of items is never answered together")
    if cov.to_numpy().sum() == 0 or (pd.Series(cov.to_numpy().diagonal()) == 0).all():
        # alpha = k/(k-1) (1 - sum var_i / var_total) is 0/0: no consistency to measure
        raise NotEstimable(ZERO_VARIANCE, f"the {n} responses give every item the same score")
    alpha, _ = pg.cronbach_alpha(data=items.astype(float), ci=ci, nan_policy="pairwise")
    df1, df2 = n - 1, (n - 1) * (k - 1)
    tail = (1 - ci) / 2
    out = {"alpha": float(alpha), "n": int(n), "n_complete": n_complete, "n_incomplete": int(n - n_complete),
           "k": int(k), "ci_level": ci, "ci_method": "Feldt", "missing": "pairwise",
           "conf_low": float(1 - (1 - alpha) * stats.f.isf(tail, df1, df2)),
           "conf_high": float(1 - (1 - alpha) * stats.f.isf(1 - tail, df1, df2)),
           "acceptable": bool(alpha > THRESHOLD), "estimable": True}
    if n > n_complete:
        out["missing_note"] = (f"{n - n_complete} of {n} questionnaires incomplete: alpha from the "
                               "pairwise-complete item covariances (psych::alpha's default), not "
                               "listwise")
    return out


def scale_items(godspeed: pd.DataFrame, scale: str, by: list[str]) -> pd.DataFrame:
    """The wide item table of one scale: one row per ``by`` combination (e.g. participant and
    group), one column per item."""
    rows = godspeed[godspeed["scale"] == scale]
    if rows.empty:
        raise NotEstimable("no responses", f"no Godspeed answers for scale {scale!r}")
    return rows.pivot_table(index=by, columns="item", values="score", aggfunc="first")


def scale_reliability(godspeed: pd.DataFrame, scales: tuple[str, ...]) -> list[dict]:
    """Alpha per scale over every questionnaire filled in (participant x group), and per group.
    Each record: ``scale``, ``group`` ("all" or a group), the :func:`cronbach_alpha` keys and a
    ``warning`` when alpha <= 0.7."""
    out = []
    for scale in scales:
        try:
            wide = scale_items(godspeed, scale, ["participant", "group"])
        except NotEstimable as exc:
            out.append({"scale": scale, "group": "all", "alpha": None, "n": 0, "k": 0, "estimable": False,
                        "reason": exc.reason, "note": str(exc), "acceptable": False})
            continue
        parts = [("all", wide)] + [(g, w) for g, w in wide.groupby(level="group")]
        for group, table in parts:
            rec = {"scale": scale, "group": str(group)}
            try:
                rec.update(cronbach_alpha(table))
            except NotEstimable as exc:
                rec.update(alpha=None, n=int(len(table.dropna())), k=int(table.shape[1]),
                           estimable=False, reason=exc.reason, note=str(exc), acceptable=False)
                out.append(rec)
                continue
            except ValueError as exc:
                rec.update(alpha=None, estimable=False, reason=str(exc), note=str(exc),
                           acceptable=False)
                out.append(rec)
                continue
            if not rec["acceptable"]:
                rec["warning"] = (f"alpha = {rec['alpha']:.3f} <= {THRESHOLD}: the items of "
                                  f"{scale} are not internally consistent enough to collapse "
                                  "them into one median without caution")
            out.append(rec)
    return out
