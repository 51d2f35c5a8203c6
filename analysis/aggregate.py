"""Part B aggregation: each participant's mean rating within each level of one conditioning factor.

The paper aggregates "for each participant within each level of the two independent variables
v_cond and a_cond ... based on the mean" (Statistical analysis), one factor at a time.
"""
from __future__ import annotations

import pandas as pd

from .data import A_LEVELS, RATINGS, V_LEVELS

FACTORS = {"v_cond": V_LEVELS, "a_cond": A_LEVELS}


def check_levels(ratings: pd.DataFrame, factor: str) -> None:
    """Raise ``ValueError`` when ``factor`` is not a known conditioning factor or holds an
    unknown level (the message names the rows)."""
    if factor not in FACTORS:
        raise ValueError(f"unknown factor {factor!r}; expected one of {sorted(FACTORS)}")
    missing = [c for c in ("participant", factor) if c not in ratings.columns]
    if missing:
        raise ValueError(f"ratings: missing column(s) {missing}")
    bad = ~ratings[factor].isin(FACTORS[factor])
    if bad.any():
        rows = list(ratings.index[bad][:5])
        raise ValueError(f"ratings: column {factor!r} holds unknown level(s) "
                         f"{sorted(set(ratings.loc[bad, factor].astype(str)))} at row(s) {rows}; "
                         f"expected one of {list(FACTORS[factor])}")


def participant_means(ratings: pd.DataFrame, factor: str,
                      dvs: tuple[str, ...] = RATINGS) -> pd.DataFrame:
    """Per participant and level of ``factor``: the mean of each rating in ``dvs``.

    Returns a long frame with columns ``participant``, ``factor`` (ordered categorical in the
    paper's level order), ``n_trials`` and one column per rating. A participant with no trial in
    a level simply has no row for it (the ANOVA then drops them and says so).
    """
    check_levels(ratings, factor)
    missing = [c for c in dvs if c not in ratings.columns]
    if missing:
        raise ValueError(f"ratings: missing rating column(s) {missing}")
    df = ratings[["participant", factor, *dvs]].copy()
    df["participant"] = df["participant"].astype(str)
    df[factor] = pd.Categorical(df[factor], categories=FACTORS[factor], ordered=True)
    grouped = df.groupby(["participant", factor], observed=True)
    out = grouped[list(dvs)].mean()
    out.insert(0, "n_trials", grouped.size())
    return out.reset_index()


def summary_table(ratings: pd.DataFrame, dvs: tuple[str, ...] = RATINGS) -> list[dict]:
    """The paper's summary table: mean and SD (n - 1) of the aggregated ratings per level of
    v_cond and of a_cond, for each rating. One record per (rating, factor, level)."""
    records = []
    for factor in FACTORS:
        means = participant_means(ratings, factor, dvs)
        for dv in dvs:
            for level, values in means.groupby(factor, observed=True)[dv]:
                records.append({"rating": dv, "factor": factor, "level": str(level),
                                "n": int(values.size), "mean": float(values.mean()),
                                "sd": float(values.std(ddof=1))})
    return records


def participant_profile(participants: pd.DataFrame) -> dict:
    """The paper's participant profile: N, counts by sex, and mean, SD (n - 1), min and max of
    age and of self-reported robot experience (columns absent from the table are left out)."""
    out: dict = {"n": int(len(participants))}
    if "sex" in participants.columns:
        out["sex"] = {str(k): int(v) for k, v in participants["sex"].value_counts().sort_index().items()}
    for col in ("age", "robot_experience"):
        if col in participants.columns:
            x = pd.to_numeric(participants[col], errors="coerce").dropna()
            out[col] = {"n": int(x.size), "mean": float(x.mean()) if x.size else None,
                        "sd": float(x.std(ddof=1)) if x.size > 1 else None,
                        "min": float(x.min()) if x.size else None,
                        "max": float(x.max()) if x.size else None}
    return out


def response_distribution(df: pd.DataFrame, response: str, by: str, levels: list,
                          responses: list) -> list[dict]:
    """Counts and percentages of each response within each level of ``by`` (the stacked
    percentage bars of the paper): records ``{level, response, count, percent}``."""
    counts = pd.crosstab(df[by].astype(str), df[response]).reindex(
        index=[str(x) for x in levels], columns=responses, fill_value=0).fillna(0)
    out = []
    for level, row in counts.iterrows():
        total = row.sum()
        for resp, count in row.items():
            out.append({"level": level, "response": float(resp) if isinstance(resp, float) else resp,
                        "count": int(count), "percent": float(100 * count / total) if total else None})
    return out
