"""The study data as the analysis sees it: the tidy tables of the export format.

``../shared/study-data-format.md`` is the contract; ``analysis.io`` reads a directory in that
format into a ``StudyData`` (validated), and every statistical function takes its tables.
Plain pandas: no Django.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

V_LEVELS = ("negative", "neutral", "positive")   # v_cond, decoder label c = 0, 0.5, 1
A_LEVELS = ("low", "medium", "high")             # a_cond, sampling radius 3, 4, 5
GROUPS = ("designed_pre", "generated_pre", "designed_post", "generated_post")
SCALES = ("anthropomorphism", "animacy")
GODSPEED_ITEMS = {
    "anthropomorphism": ("fake_natural", "machinelike_humanlike", "unconscious_conscious",
                         "artificial_lifelike", "rigid_elegant"),
    "animacy": ("dead_alive", "stagnant_lively", "mechanical_organic", "artificial_lifelike",
                "inert_interactive", "apathetic_responsive"),
}
RATINGS = ("valence", "arousal", "dominance")    # Part B sliders, floats in [0, 1]
LIKERT_ITEMS = ("attention", "emotion")          # Part B Likert items, integers 1-5


@dataclass
class StudyData:
    """One study's responses. Each frame has the columns of the export format (extra columns,
    such as ``excluded`` and ``simulated``, may be present)."""

    participants: pd.DataFrame
    ratings: pd.DataFrame
    godspeed: pd.DataFrame
    stimuli: pd.DataFrame | None = None
    presentations: pd.DataFrame | None = None
    simulated: bool = False
    protocol_version: str = ""
    notes: list[str] = field(default_factory=list)  # stated exclusions and decisions on loading
    left_out: dict[str, int] = field(default_factory=dict)  # previews and bots left out on loading, by kind
