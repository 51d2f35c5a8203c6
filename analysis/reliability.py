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
    """Alpha of ``items`` (rows = responses, columns = items; complete rows only, as psych's
    ``use = "complete.obs"``): ``alpha``, ``conf_low``, ``conf_high``, ``n``, ``k``.

    The Feldt interval uses n = the complete rows; psych (and pingouin) use every row, so with
    incomplete rows their interval is narrower. With complete data they agree."""
    complete = items.dropna()
    n, k = complete.shape
    if k < 2:
        raise ValueError(f"Cronbach's alpha needs at least 2 items, got {k}")
    if n < 3:
        raise ValueError(f"Cronbach's alpha needs at least 3 complete responses, got {n}")
    values = complete.to_numpy(dtype=float)
    if values.sum(axis=1).var() == 0 or (values.var(axis=0) == 0).all():
        # alpha = k/(k-1) (1 - sum var_i / var_total) is 0/0: no consistency to measure
        raise NotEstimable(ZERO_VARIANCE, f"the {n} responses give every item the same score")
    alpha, _ = pg.cronbach_alpha(data=complete.astype(float), ci=ci)
    df1, df2 = n - 1, (n - 1) * (k - 1)
    tail = (1 - ci) / 2
    return {"alpha": float(alpha), "n": int(n), "k": int(k), "ci_level": ci, "ci_method": "Feldt",
            "conf_low": float(1 - (1 - alpha) * stats.f.isf(tail, df1, df2)),
            "conf_high": float(1 - (1 - alpha) * stats.f.isf(1 - tail, df1, df2)),
            "acceptable": bool(alpha > THRESHOLD), "estimable": True}


def scale_items(godspeed: pd.DataFrame, scale: str, by: list[str]) -> pd.DataFrame:
    """The wide item table of one scale: one row per ``by`` combination (e.g. participant and
    group), one column per item."""
    rows = godspeed[godspeed["scale"] == scale]
    if rows.empty:
        raise ValueError(f"godspeed: no responses for scale {scale!r}")
    return rows.pivot_table(index=by, columns="item", values="score", aggfunc="first")


def scale_reliability(godspeed: pd.DataFrame, scales: tuple[str, ...]) -> list[dict]:
    """Alpha per scale over every questionnaire filled in (participant x group), and per group.
    Each record: ``scale``, ``group`` ("all" or a group), the :func:`cronbach_alpha` keys and a
    ``warning`` when alpha <= 0.7."""
    out = []
    for scale in scales:
        wide = scale_items(godspeed, scale, ["participant", "group"])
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
