"""The wording keys as the experimenter's wording page shows them: grouped by the step where a
participant reads them, each with a plain label and a preview of the text as it is shown
(placeholders filled in with example values)."""
from __future__ import annotations

import string
from dataclasses import dataclass

# Example values of the protocol's placeholders, as a participant of the paper's protocol sees them.
EXAMPLES = {"n": "9", "sliders": "valence, arousal, dominance", "part": "B", "position": "4", "total": "18",
            "valence": "unhappy - happy", "arousal": "calm - excited"}
# (key prefix, the step's title), in the order a participant meets them; the first match wins.
GROUPS = [
    ("consent.", "Consent page"),
    ("demographics.", "About you (demographics)"),
    ("sex.", "About you (demographics)"),
    ("intro.A.", "Part A: introduction"),
    ("godspeed.", "Parts A and C: the Godspeed questionnaire"),
    ("intro.practice.", "Part B: practice introduction"),
    ("intro.B.", "Part B: introduction"),
    ("task_question", "Part B: the rating page"),
    ("slider.", "Part B: the rating page"),
    ("likert", "Part B: the two statements"),
    ("intro.C.", "Part C: introduction"),
    ("debrief.", "Debrief (the last page)"),
    ("progress.", "Progress line (every page)"),
    ("button.", "Buttons (every page)"),
]
WORDS = {"left": "left end", "right": "right end", "title": "title", "agree": "agreement box", "text": "text"}


@dataclass
class Group:
    title: str
    keys: list[str]


def group_of(key: str) -> str:
    return next((title for prefix, title in GROUPS if key.startswith(prefix)), "Other")


def grouped(keys: list[str]) -> list[Group]:
    """``keys`` in groups of :data:`GROUPS`' order (keys keep their order inside a group)."""
    order = list(dict.fromkeys(title for _, title in GROUPS)) + ["Other"]
    groups = {title: Group(title, []) for title in order}
    for key in keys:
        groups[group_of(key)].keys.append(key)
    return [g for g in groups.values() if g.keys]


def label(key: str) -> str:
    """A plain label: ``godspeed.animacy.dead_alive.left`` -> ``animacy: dead / alive, left end``."""
    parts = key.split(".")
    if parts[0] == "godspeed" and len(parts) == 4:
        return f"{parts[1]}: {parts[2].replace('_', ' / ')}, {WORDS.get(parts[3], parts[3])}"
    if parts[0] == "intro" and len(parts) == 3:
        return "title" if parts[2] == "title" else f"paragraph {parts[2]}"
    if parts[0] in ("slider",) and len(parts) == 3:
        return f"{parts[1]} slider, {WORDS.get(parts[2], parts[2])}"
    if parts[0] == "likert_choice":
        return f"answer {parts[1]} of 5"
    rest = parts[1:] or parts
    return " ".join(WORDS.get(p, p.replace("_", " ")) for p in rest)


def preview(text: str) -> str:
    """``text`` as a participant reads it, with the example values of its placeholders (text that
    is not a format string is shown as written)."""
    try:
        names = {name for _, name, _, _ in string.Formatter().parse(text) if name}
        return text.format(**{name: EXAMPLES.get(name, "{" + name + "}") for name in names})
    except (ValueError, IndexError, KeyError, AttributeError):
        return text
