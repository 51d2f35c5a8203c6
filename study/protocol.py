"""The study protocol, declared once (paper, Section "Evaluation study").

Everything a participant goes through is here as data: the flow, the counts, the questionnaire
items with their wording and coding, the sliders and the Likert items. A study may override the
counts (``Study.counts``); the defaults are the paper's. ``Protocol.steps(plan)`` expands the flow
into the participant's list of steps, which ``Participant.step`` indexes.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields

PROTOCOL_VERSION = "rebl-study/1"

# The flow, top to bottom (the parts are defined below).
FLOW = ("consent", "demographics", "A", "B", "C", "debrief")

# Generator conditioning levels (paper, "Valence, arousal and dominance ratings").
V_CONDS = {"negative": 0.0, "neutral": 0.5, "positive": 1.0}  # label c fed to the decoder
A_CONDS = {"low": 3.0, "medium": 4.0, "high": 5.0}  # latent sampling radius

SETS = ("designed", "generated")

# Godspeed Questionnaire Series (Bartneck et al. 2009): 5-point semantic differentials,
# 1 = the left word, 5 = the right word. (item code, left, right)
GODSPEED_SCALES: dict[str, tuple[tuple[str, str, str], ...]] = {
    "anthropomorphism": (
        ("fake_natural", "Fake", "Natural"),
        ("machinelike_humanlike", "Machinelike", "Humanlike"),
        ("unconscious_conscious", "Unconscious", "Conscious"),
        ("artificial_lifelike", "Artificial", "Lifelike"),
        ("rigid_elegant", "Moving rigidly", "Moving elegantly"),
    ),
    "animacy": (
        ("dead_alive", "Dead", "Alive"),
        ("stagnant_lively", "Stagnant", "Lively"),
        ("mechanical_organic", "Mechanical", "Organic"),
        ("artificial_lifelike", "Artificial", "Lifelike"),
        ("inert_interactive", "Inert", "Interactive"),
        ("apathetic_responsive", "Apathetic", "Responsive"),
    ),
}
GODSPEED_POINTS = 5

# Part B sliders in the manner of the Affective Slider (Betella & Verschure 2016), plus dominance.
# (field, left title, right title); values in [0, 1] in SLIDER_STEPS steps, no number shown.
SLIDERS = (
    ("valence", "Displeased", "Pleased"),
    ("arousal", "Inactive", "Active"),
    ("dominance", "Submissive", "Dominant"),
)
SLIDER_STEPS = 100
TASK_QUESTION = "How does the robot feel?"

# Part B's second view: 5-point Likert items, 1 = strongly disagree ... 5 = strongly agree.
LIKERT_ITEMS = (
    ("attention", "The robot's behaviour draws my attention"),
    ("emotion", "The robot's expression was emotional"),
)
LIKERT_CHOICES = (
    (1, "Strongly disagree"),
    (2, "Disagree"),
    (3, "Neither agree nor disagree"),
    (4, "Agree"),
    (5, "Strongly agree"),
)

# Demographics (paper, "Participant's profile").
AGE_RANGE = (18, 120)
EXPERIENCE_RANGE = (0, 10)  # 0 = no experience at all, 10 = extremely familiar
SEX_CHOICES = (("F", "Female"), ("M", "Male"), ("X", "Other / prefer not to say"))

DEFAULT_CONSENT_TEXT = (
    "You are invited to take part in a study of a robot's body language. You will watch the humanoid "
    "robot Pepper perform short animations and answer questions about them. It takes about 25 minutes. "
    "Your answers are stored under a random code, never with your name, and are used for research "
    "only. You may stop at any time without giving a reason."
)


@dataclass(frozen=True)
class Protocol:
    """The counts of the protocol; the defaults are the paper's."""

    godspeed_animations: int = 9  # per set (designed, generated) in each of Parts A and C
    practice_trials: int = 3  # before Part B
    trials_per_cell: int = 2  # Part B: per v_cond x a_cond cell (9 cells: 18 trials)
    version: str = PROTOCOL_VERSION

    @classmethod
    def from_overrides(cls, overrides: dict | None) -> "Protocol":
        """The paper's protocol with ``overrides`` (a study's ``counts``) applied; raises
        ValueError naming an unknown key or a value that is not a whole number >= 1."""
        overrides = dict(overrides or {})
        known = {f.name for f in fields(cls) if f.name != "version"}
        for key, value in overrides.items():
            if key not in known:
                raise ValueError(f"unknown protocol count {key!r}: expected one of {sorted(known)}")
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"protocol count {key!r} must be a whole number >= 1, got {value!r}")
        return cls(**overrides)

    def as_dict(self) -> dict:
        return asdict(self)

    @property
    def rating_trials(self) -> int:
        return self.trials_per_cell * len(V_CONDS) * len(A_CONDS)

    def steps(self, order: dict[str, list[str]]) -> list[dict]:
        """The participant's steps, in order. ``order``: per Godspeed part, which set comes first,
        e.g. ``{"A": ["designed", "generated"], "C": ["generated", "designed"]}``.

        Each step is a dict: ``kind`` (consent, demographics, intro, watch, godspeed, rate,
        likert, debrief), and ``part``, ``set``, ``position`` where they apply.
        """
        steps: list[dict] = []
        for section in FLOW:
            if section in ("consent", "demographics", "debrief"):
                steps.append({"kind": section})
            elif section in ("A", "C"):
                steps.append({"kind": "intro", "part": section})
                for position, set_ in enumerate(order[section], start=1):
                    trial = {"part": section, "set": set_, "position": position}
                    steps += [{"kind": "watch", **trial}, {"kind": "godspeed", **trial}]
            elif section == "B":
                steps.append({"kind": "intro", "part": "practice"})
                for part, n in (("practice", self.practice_trials), ("B", self.rating_trials)):
                    if part == "B":
                        steps.append({"kind": "intro", "part": "B"})
                    for position in range(1, n + 1):
                        trial = {"part": part, "set": "", "position": position}
                        steps += [{"kind": "rate", **trial}, {"kind": "likert", **trial}]
        return steps


# What the participant reads at the start of each part ({n}: the part's count).
INTROS: dict[str, tuple[str, tuple[str, ...]]] = {
    "A": ("Part A", (
        "You will watch the robot perform two series of {n} short animations each. The animations "
        "of a series play one after the other, without a pause.",
        "After each series, you will describe your impression of the robot with a few pairs of words.",
    )),
    "practice": ("Part B: practice", (
        "In this part you will watch one animation at a time and tell us how the robot feels.",
        "Press Play to watch the animation. When it has ended, click on each of the three lines "
        "({sliders}) at the point that fits how the robot seems. There are no right or wrong answers.",
        "You can watch the animation again as often as you like. After the sliders, two short "
        "statements follow. We start with {n} practice trials, so that you can get used to the sliders.",
    )),
    "B": ("Part B", (
        "The practice is over. Now come {n} trials, in the same way: watch, set the three sliders, "
        "answer the two statements.",
    )),
    "C": ("Part C", (
        "As in Part A, you will watch two more series of {n} animations, each followed by the same "
        "pairs of words. These are different animations from the ones you saw before.",
    )),
}


# The participant's progress line on each kind of step ({part}, {position}, {total}); an intro
# page says its part's title (INTROS). Positions count from 1, as the experimenter's pages do.
PROGRESS_LABELS: dict[str, str] = {
    "consent": "Information and consent",
    "demographics": "About you",
    "watch": "Part {part}, series {position} of {total}",
    "godspeed": "Part {part}, series {position} of {total}",
    "practice": "Part B: practice, trial {position} of {total}",
    "B": "Part B, trial {position} of {total}",
    "debrief": "Finished",
}


def slider_words(name: str) -> str:
    """A slider's two titles as the participant reads them: ``"Displeased – Pleased"``."""
    left, right = next((left, right) for field, left, right in SLIDERS if field == name)
    return f"{left} – {right}"


# The debrief's few words on the study; {valence} and {arousal}: the sliders' words.
DEBRIEF_ABOUT = (
    "About this study: it compares animations designed by professional animators with animations "
    "generated by a machine-learning model that was asked for a particular valence ({valence}) and "
    "arousal ({arousal}). Your ratings tell us whether people read the intended emotions in the "
    "generated animations."
)


def intro_paragraphs(part: str, counts: Protocol) -> tuple[str, list[str]]:
    """The title and paragraphs of the intro of ``part``, with its count and the sliders' words."""
    title, paragraphs = INTROS[part]
    sliders = ", ".join(slider_words(name) for name, _, _ in SLIDERS)
    return title, [p.format(n=intro_count(part, counts), sliders=sliders) for p in paragraphs]


def debrief_about() -> str:
    return DEBRIEF_ABOUT.format(valence=slider_words("valence"), arousal=slider_words("arousal"))


def intro_count(part: str, counts: Protocol) -> int:
    """The number the intro of ``part`` announces."""
    return {"A": counts.godspeed_animations, "C": counts.godspeed_animations,
            "practice": counts.practice_trials, "B": counts.rating_trials}[part]
