"""The study protocol, declared once (paper, Section "Evaluation study").

Everything a participant goes through is here as data: the flow, the counts, the questionnaire
items with their wording and coding, the sliders and the Likert items. A study may override the
counts (``Study.counts``); the defaults are the paper's. ``Protocol.steps(plan)`` expands the flow
into the participant's list of steps, which ``Participant.step`` indexes.

Every string a participant reads is marked for translation (``gettext_lazy``: it is translated
when shown, in the participant's language) and has a key in ``WORDING``, by which a study can
override it (``study.wording``); the codes (item names, fields, part names) are not translated.
"""
from __future__ import annotations

import re
from dataclasses import asdict, dataclass, fields

from django.utils.translation import gettext_lazy as _

def gettext_noop(message: str) -> str:
    """Marks ``message`` for translation without translating it (makemessages finds it by this
    name). Django's own needs the settings when this module is imported, and the bots and the
    load bench use the protocol without a Django set-up."""
    return message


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
        ("fake_natural", _("Fake"), _("Natural")),
        ("machinelike_humanlike", _("Machinelike"), _("Humanlike")),
        ("unconscious_conscious", _("Unconscious"), _("Conscious")),
        ("artificial_lifelike", _("Artificial"), _("Lifelike")),
        ("rigid_elegant", _("Moving rigidly"), _("Moving elegantly")),
    ),
    "animacy": (
        ("dead_alive", _("Dead"), _("Alive")),
        ("stagnant_lively", _("Stagnant"), _("Lively")),
        ("mechanical_organic", _("Mechanical"), _("Organic")),
        ("artificial_lifelike", _("Artificial"), _("Lifelike")),
        ("inert_interactive", _("Inert"), _("Interactive")),
        ("apathetic_responsive", _("Apathetic"), _("Responsive")),
    ),
}
GODSPEED_POINTS = 5

# Part B sliders in the manner of the Affective Slider (Betella & Verschure 2016), plus dominance.
# (field, left title, right title); values in [0, 1] in SLIDER_STEPS steps, no number shown.
SLIDERS = (
    ("valence", _("Displeased"), _("Pleased")),
    ("arousal", _("Inactive"), _("Active")),
    ("dominance", _("Submissive"), _("Dominant")),
)
SLIDER_STEPS = 100
TASK_QUESTION = _("How does the robot feel?")

# Part B's second view: 5-point Likert items, 1 = strongly disagree ... 5 = strongly agree.
LIKERT_ITEMS = (
    ("attention", _("The robot's behaviour draws my attention")),
    ("emotion", _("The robot's expression was emotional")),
)
LIKERT_CHOICES = (
    (1, _("Strongly disagree")),
    (2, _("Disagree")),
    (3, _("Neither agree nor disagree")),
    (4, _("Agree")),
    (5, _("Strongly agree")),
)

# Demographics (paper, "Participant's profile").
AGE_RANGE = (18, 120)
EXPERIENCE_RANGE = (0, 10)  # 0 = no experience at all, 10 = extremely familiar
# "Other" and "prefer not to say" are separate answers (O, N). Studies before that split stored X
# ("Other / prefer not to say"): it stays a readable code (Participant.Sex, the codebook, the
# analysis), but no participant is offered it any more.
SEX_CHOICES = (("F", _("Female")), ("M", _("Male")), ("O", _("Other")), ("N", _("Prefer not to say")))
SEX_CODES = ("F", "M", "O", "N", "X")  # every code a stored answer may hold, X the merged old one
# Wording keys of answers no longer offered: a study's override of one stays valid and is kept
# (its stored wording never changes under it), but it is shown nowhere.
LEGACY_WORDING = {"sex.X": gettext_noop("Other / prefer not to say")}

# The consent text a new study starts with (``Study.consent_text``); marked for translation, shown
# translated while the study keeps it unchanged (``study.wording``).
DEFAULT_CONSENT_TEXT = gettext_noop(
    "You are invited to take part in a study of a robot's body language. You will watch the humanoid "
    "robot Pepper perform short animations and answer questions about them. It takes about 25 minutes. "
    "Your answers are stored under a random code, never with your name, and are used for research "
    "only. You may stop at any time without giving a reason."
)


# Largest value of any count (a sanity bound: the stimulus library limits them long before,
# study.participant.plan.count_errors; a count is also a loop bound of every plan draw).
MAX_COUNT = 100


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
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_COUNT:
                raise ValueError(f"protocol count {key!r} must be a whole number from 1 to {MAX_COUNT}, got {value!r}")
        return cls(**overrides)

    def as_dict(self) -> dict:
        return asdict(self)

    @property
    def rating_trials(self) -> int:
        return self.trials_per_cell * len(V_CONDS) * len(A_CONDS)

    def steps(self, order: dict[str, list[str]], attention_after: tuple[int, ...] | list[int] = ()) -> list[dict]:
        """The participant's steps, in order. ``order``: per Godspeed part, which set comes first,
        e.g. ``{"A": ["designed", "generated"], "C": ["generated", "designed"]}``.

        Each step is a dict: ``kind`` (consent, demographics, intro, watch, godspeed, rate,
        likert, debrief), and ``part``, ``set``, ``position`` where they apply.
        ``attention_after``: the Part B trial positions each followed by an attention check (a
        ``rate`` step of part ``attention``, numbered 1, 2, ... in order), none by default.
        """
        steps: list[dict] = []
        checks = 0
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
                        if part == "B":
                            for _after in range(list(attention_after).count(position)):
                                checks += 1
                                steps.append({"kind": "rate", "part": "attention", "set": "", "position": checks})
        return steps


# What the participant reads at the start of each part ({n}: the part's count).
INTROS: dict[str, tuple[str, tuple[str, ...]]] = {
    "A": (_("Part A"), (
        _("You will watch the robot perform two series of {n} short animations each. The animations "
          "of a series play one after the other, without a pause."),
        _("After each series, you will describe your impression of the robot with a few pairs of words."),
    )),
    "practice": (_("Part B: practice"), (
        _("In this part you will watch one animation at a time and tell us how the robot feels."),
        _("Press Play to watch the animation. When it has ended, click on each of the three lines "
          "({sliders}) at the point that fits how the robot seems. There are no right or wrong answers."),
        _("You can watch the animation again as often as you like. After the sliders, two short "
          "statements follow. We start with {n} practice trials, so that you can get used to the sliders."),
    )),
    "B": (_("Part B"), (
        _("The practice is over. Now come {n} trials, in the same way: watch, set the three sliders, "
          "answer the two statements."),
    )),
    "C": (_("Part C"), (
        _("As in Part A, you will watch two more series of {n} animations, each followed by the same "
          "pairs of words. These are different animations from the ones you saw before."),
    )),
}


# The participant's progress line on each kind of step ({part}, {position}, {total}); an intro
# page says its part's title (INTROS). Positions count from 1, as the experimenter's pages do.
PROGRESS_LABELS: dict[str, str] = {
    "consent": _("Information and consent"),
    "demographics": _("About you"),
    "watch": _("Part {part}, series {position} of {total}"),
    "godspeed": _("Part {part}, series {position} of {total}"),
    "practice": _("Part B: practice, trial {position} of {total}"),
    "B": _("Part B, trial {position} of {total}"),
    "attention": _("Part B"),  # an attention check, between two Part B trials: no trial number of its own
    "debrief": _("Finished"),
}

# The debrief's few words on the study; {valence} and {arousal}: the sliders' words.
DEBRIEF_ABOUT = _(
    "About this study: it compares animations designed by professional animators with animations "
    "generated by a machine-learning model that was asked for a particular valence ({valence}) and "
    "arousal ({arousal}). Your ratings tell us whether people read the intended emotions in the "
    "generated animations."
)

CONSENT_AGREE = _("I have read the information above and I agree to take part.")
DEMOGRAPHICS = {
    "age": _("Your age (years)"),
    "sex": _("Sex"),
    "robot_experience": _("How familiar are you with the animation capabilities of the robot Pepper? "
                          "(0 = no experience at all, 10 = extremely familiar)"),
    "experience_low": _("no experience"),
    "experience_high": _("extremely familiar"),
}
# The buttons of the participant's pages.
BUTTONS = {
    "start": _("Start"),
    "continue": _("Continue"),
    "begin": _("Begin"),
    "play": _("▶ Play"),
    "play_again": _("▶ Play again"),
    "play_series": _("▶ Play the animations"),
    "play_series_again": _("▶ Play the animations again"),
    "watch_again": _("▶ Watch again"),
    "try_again": _("▶ Try again"),
    "continue_questions": _("Continue to the questions"),
}
# The slider icons' files (study/static/study/icons/), by field: not words, so never translated.
SLIDER_ICONS = {"valence": ("displeased", "pleased"), "arousal": ("inactive", "active"),
                "dominance": ("submissive", "dominant")}


def wording_defaults() -> dict[str, object]:
    """Every string of the protocol a study may override, by key, in the order a participant meets
    them; the values are lazy (translated when shown). Keys: ``consent.text``, ``consent.agree``,
    ``demographics.*``, ``sex.F|M|O|N``, ``intro.<part>.title``, ``intro.<part>.<1..>``,
    ``godspeed.<scale>.<item>.left|right``, ``task_question``, ``slider.<field>.left|right``,
    ``likert.<field>``, ``likert_choice.<1..5>``, ``progress.<kind>``, ``debrief.about``,
    ``button.<name>``."""
    words: dict[str, object] = {"consent.text": _(DEFAULT_CONSENT_TEXT), "consent.agree": CONSENT_AGREE}
    words.update({f"demographics.{k}": v for k, v in DEMOGRAPHICS.items()})
    words.update({f"sex.{k}": v for k, v in SEX_CHOICES})
    for part, (title, paragraphs) in INTROS.items():
        words[f"intro.{part}.title"] = title
        words.update({f"intro.{part}.{i}": p for i, p in enumerate(paragraphs, start=1)})
    for scale, items in GODSPEED_SCALES.items():
        for item, left, right in items:
            words[f"godspeed.{scale}.{item}.left"], words[f"godspeed.{scale}.{item}.right"] = left, right
    words["task_question"] = TASK_QUESTION
    for field, left, right in SLIDERS:
        words[f"slider.{field}.left"], words[f"slider.{field}.right"] = left, right
    words.update({f"likert.{k}": v for k, v in LIKERT_ITEMS})
    words.update({f"likert_choice.{k}": v for k, v in LIKERT_CHOICES})
    words.update({f"progress.{k}": v for k, v in PROGRESS_LABELS.items()})
    words["debrief.about"] = DEBRIEF_ABOUT
    words.update({f"button.{k}": v for k, v in BUTTONS.items()})
    return words


def intro_count(part: str, counts: Protocol) -> int:
    """The number the intro of ``part`` announces."""
    return {"A": counts.godspeed_animations, "C": counts.godspeed_animations,
            "practice": counts.practice_trials, "B": counts.rating_trials}[part]


# --- Online studies (issue 16) ----------------------------------------------------------------

# Attention checks: instructed-response trials in Part B (off by default, as in the paper). The
# trial plays an animation as a rating trial does, with this instruction above the sliders; it
# passes when every slider is at least ATTENTION_PASS_MIN (the right end is 1). Not a rating:
# it is exported in attention.csv, never in ratings.csv.
MAX_ATTENTION_CHECKS = 10
ATTENTION_INSTRUCTION = _("Attention check: for this one, set every slider fully to the right.")
ATTENTION_PASS_MIN = 0.95  # within 5 of the 100 steps of the right end


def attention_passed(values: list[float | None]) -> bool:
    """True when every slider of an attention check was set (fully) to the right."""
    return all(v is not None and v >= ATTENTION_PASS_MIN for v in values)


# Recruitment platforms: the open link's query parameters; the first is the participant's id.
RECRUITMENT_PRESETS: dict[str, tuple[str, ...]] = {
    "prolific": ("PROLIFIC_PID", "STUDY_ID", "SESSION_ID"),
    "sona": ("id",),
    "mturk": ("workerId", "assignmentId"),
}
# The platform's own per-session value, where it has one (issue 21): sent with the id on every
# arrival of that session, unknown to someone who knows only the id. A returning id resumes with
# it (as it came the first time) or with the browser's resume cookie (study.online.resume).
SESSION_PARAMETERS: tuple[str, ...] = ("SESSION_ID", "assignmentId")
# What a platform's id looks like (by parameter name); any other parameter: ID_PATTERN.
ID_PATTERNS: dict[str, re.Pattern] = {
    "PROLIFIC_PID": re.compile(r"^[0-9a-f]{24}$"),  # Prolific ids are 24 hex digits
    "id": re.compile(r"^[0-9]{1,12}$"),  # SONA's %SURVEY_CODE%: digits
    "workerId": re.compile(r"^A[A-Z0-9]{5,30}$"),  # MTurk worker ids: 'A' and capitals/digits
}
ID_PATTERN = re.compile(r"^[A-Za-z0-9_.:-]{1,100}$")
PARAMETER_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,39}$")


def id_pattern(parameter: str) -> re.Pattern:
    return ID_PATTERNS.get(parameter, ID_PATTERN)


def check_id_parameters(value) -> None:
    """Raise ValueError unless ``value`` is a list of 1-5 distinct query parameter names."""
    if not isinstance(value, list) or not 1 <= len(value) <= 5:
        raise ValueError(f"id parameters must be a list of 1 to 5 query parameter names, got {value!r}")
    for name in value:
        if not isinstance(name, str) or not PARAMETER_NAME.match(name):
            raise ValueError(f"{name!r} is not a query parameter name (letters, digits, '_'; at most 40)")
    if len(set(value)) != len(value):
        raise ValueError(f"id parameters repeat a name: {value!r}")


# The device check before consent (study/static/study/device_check.js runs it in the browser).
MIN_WINDOW = (360, 600)  # width, height in CSS pixels
DEVICE_PROBLEMS = {
    "webgl2": _("Your browser cannot draw 3D graphics (WebGL 2), which the robot needs. Please use a "
                "recent Chrome, Firefox, Edge or Safari, with hardware acceleration switched on."),
    "module_worker": _("Your browser does not support module workers, which the robot's animation "
                       "needs. Please update your browser or use a recent Chrome, Firefox, Edge or Safari."),
    "window": _("Your browser window is too small (at least %(width)d x %(height)d pixels are needed; "
                "yours is %(actual)s). Please enlarge the window or use a larger screen."),
    "crawler": _("This page is for study participants in a web browser; automated visitors are not admitted."),
    "no_check": _("Your browser did not complete the check (JavaScript must be switched on)."),
}
# User agents of crawlers, link previewers and scripts: they never get a participant.
CRAWLER_AGENT = re.compile(
    r"bot|crawl|spider|slurp|preview|facebookexternalhit|embedly|curl|wget|python|httpclient|"
    r"java/|go-http|libwww|headlesschrome|phantomjs|scrapy", re.IGNORECASE)
