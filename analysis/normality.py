"""Shapiro-Wilk normality test per level, as ``df %>% group_by(level) %>% shapiro_test(value)``.

scipy's ``shapiro`` is the same algorithm as R's ``shapiro.test`` (Royston's AS R94).
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats


def shapiro_by_level(df: pd.DataFrame, value: str, by: str) -> list[dict]:
    """One record per level of ``by``: ``level``, ``n``, ``W``, ``p``, ``normal`` (p > .05).
    A level with fewer than 3 values gets ``W``/``p`` None and a ``note``."""
    return [_shapiro(str(level), values.dropna().to_numpy(dtype=float))
            for level, values in df.groupby(by, observed=True)[value]]


def shapiro_columns(x: np.ndarray, levels: list[str]) -> list[dict]:
    """As :func:`shapiro_by_level` for the columns of ``x`` (subjects x levels), no pandas."""
    x = np.asarray(x, dtype=float)
    return [_shapiro(level, x[~np.isnan(x[:, j]), j]) for j, level in enumerate(levels)]


def _shapiro(level: str, x: np.ndarray) -> dict:
    """Shapiro-Wilk of one level's values, as a record (untestable levels say why)."""
    if x.size < 3:
        return {"level": level, "n": int(x.size), "W": None, "p": None,
                "normal": None, "note": "fewer than 3 values: not tested"}
    if x.max() == x.min():
        return {"level": level, "n": int(x.size), "W": None, "p": None,
                "normal": None, "note": "all values identical: not tested"}
    w, p = stats.shapiro(x)
    return {"level": level, "n": int(x.size), "W": float(w), "p": float(p),
            "normal": bool(p > 0.05)}


def qq_points(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(theoretical, sample)`` of a normal QQ plot as R's ``qqnorm`` (and ggpubr's
    ``ggqqplot``): sorted sample against ``qnorm(ppoints(n))``, where ``ppoints`` is
    ``(i - a) / (n + 1 - 2a)`` with a = 3/8 for n <= 10, else 1/2. (scipy's ``probplot`` uses
    Filliben's positions instead, which differ slightly.)"""
    sample = np.sort(np.asarray(x, dtype=float)[~np.isnan(np.asarray(x, dtype=float))])
    n = sample.size
    a = 3 / 8 if n <= 10 else 0.5
    positions = (np.arange(1, n + 1) - a) / (n + 1 - 2 * a)
    return stats.norm.ppf(positions), sample
