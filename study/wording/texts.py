"""What a participant reads, in their language, with the study's own wording where it has one.

The protocol's strings (``study.protocol.wording_defaults``: Godspeed anchors, slider titles,
Likert items, consent, intros, progress lines, buttons) are translated into the participant's
language; a study may override any of them by key (``Study.wording``), e.g. to put in the
validated translation of the Godspeed questionnaire that a lab must use. An override is shown as
written, in whatever language the study runs. ``Wording`` resolves the keys for one request.
"""
from __future__ import annotations

import json
import string
from contextlib import contextmanager
from functools import cache, lru_cache

from django.conf import settings
from django.core.exceptions import ValidationError
from django.utils import translation

from study import protocol

# Longest override of a key, in characters: the consent text and the intros' paragraphs are prose.
MAX_LENGTH = 200
MAX_PROSE_LENGTH = 5000
PROSE_PREFIXES = ("consent.text", "intro.", "debrief.about", "demographics.robot_experience")
# Every protocol string together, placeholders filled in, in characters: no page shows more than
# all of them, so this bounds every participant page's text (the defaults are ~2,700 characters;
# an intro repeating {sliders} a thousand times is refused).
MAX_WORDING_CHARS = 60_000
# What a placeholder can stand for at most when the size is judged: counts and positions are
# bounded numbers (study.protocol), a part's name is a short word; the slider words are measured.
_WIDEST_NUMBER = "9" * 6
_WIDEST_PART = "x" * 40


@cache
def defaults() -> dict[str, object]:
    """The protocol's wording by key (lazy strings: the same in every language). Shared: do not
    change the dict."""
    return protocol.wording_defaults()


def placeholders(text: str) -> set[str]:
    """The ``{name}`` fields of ``text`` (str.format syntax); raises ValueError on a stray brace."""
    return {name for _, name, _, _ in string.Formatter().parse(text) if name is not None}


def fill(text: str, values: dict[str, object]) -> str:
    """``text`` with each plain ``{name}`` replaced by ``values[name]`` (``{{``/``}}`` are braces).

    Not ``str.format``: a format spec or conversion (``{n:>100000000}``, ``{n!z}``) in wording
    stored before overrides were checked is ignored rather than obeyed or raised on, and a name
    without a value stays as written, so a participant page never fails on a study's wording.
    Raises ValueError on a stray brace (``placeholders`` refuses those on input)."""
    out = []
    for literal, name, _spec, _conversion in string.Formatter().parse(text):
        out.append(literal)
        if name is not None:
            out.append(str(values[name]) if name in values else "{" + name + "}")
    return "".join(out)


def _placeholders_of_default(key: str) -> set[str]:
    with translation.override("en"):
        return placeholders(str(defaults().get(key) or protocol.LEGACY_WORDING[key]))


def max_length(key: str) -> int:
    return MAX_PROSE_LENGTH if key.startswith(PROSE_PREFIXES) else MAX_LENGTH


def validate_overrides(value) -> None:
    """A study's overrides: a JSON object of known keys to non-empty text within the key's
    length, using only the placeholders the key's default uses. Raises ValidationError naming
    the key and what was wrong."""
    if not isinstance(value, dict):
        raise ValidationError("the wording overrides must be a JSON object of key: text", code="wording_type")
    known = defaults()
    errors = []
    for key, text in value.items():
        if key not in known and key not in protocol.LEGACY_WORDING:
            errors.append(ValidationError("%(key)r is not a wording key of the protocol", code="wording_key",
                                          params={"key": key}))
        elif not isinstance(text, str) or not text.strip():
            errors.append(ValidationError("the wording of %(key)r must be non-empty text", code="wording_empty",
                                          params={"key": key}))
        elif len(text) > max_length(key):
            errors.append(ValidationError("the wording of %(key)r has %(n)d characters; at most %(max)d",
                                          code="wording_length", params={"key": key, "n": len(text), "max": max_length(key)}))
        else:
            errors += placeholder_errors(key, text)
    if not errors:
        errors += size_errors(value)
    if errors:
        raise ValidationError(errors)


def filled_sizes(overrides: dict[str, str]) -> dict[str, int]:
    """Characters of every protocol string (English defaults, the overrides in their place) with
    its placeholders filled in as widely as they can be: what the pages of a study can show."""
    with translation.override("en"):
        texts = {key: str(default) for key, default in defaults().items()}
    texts.update(overrides)

    def words(field: str) -> str:
        return f"{texts[f'slider.{field}.left']} – {texts[f'slider.{field}.right']}"

    values = {"n": _WIDEST_NUMBER, "total": _WIDEST_NUMBER, "position": _WIDEST_NUMBER, "part": _WIDEST_PART,
              "sliders": ", ".join(words(name) for name, _, _ in protocol.SLIDERS),
              "valence": words("valence"), "arousal": words("arousal")}
    return {key: len(fill(text, values)) for key, text in texts.items()}


def size_errors(overrides: dict[str, str]) -> list[ValidationError]:
    """A refusal when the wording with ``overrides`` would exceed ``MAX_WORDING_CHARS`` once its
    placeholders are filled in (naming the override that adds the most), else none."""
    sizes = filled_sizes(overrides)
    total = sum(sizes.values())
    if total <= MAX_WORDING_CHARS:
        return []
    key = max(overrides, key=lambda k: sizes[k])
    return [ValidationError(
        "the wording would make the participant's pages too large: %(total)d characters with the placeholders "
        "filled in, at most %(max)d; the wording of %(key)r alone makes %(size)d (a placeholder repeated "
        "many times multiplies its text)", code="wording_page_size",
        params={"key": key, "total": total, "max": MAX_WORDING_CHARS, "size": sizes[key]})]


def placeholder_errors(key: str, text: str) -> list[ValidationError]:
    """Why ``text`` cannot stand for ``key``'s placeholders (none when it can). Keys whose default
    has no placeholder show their text as written, braces and all."""
    expected = _placeholders_of_default(key)
    if not expected:
        return []
    try:
        used = placeholders(text)
    except ValueError as exc:
        return [ValidationError("the wording of %(key)r has a stray brace (%(error)s); write {{ or }} for a brace",
                                code="wording_brace", params={"key": key, "error": exc})]
    fields = [(name, spec, conversion) for _, name, spec, conversion in string.Formatter().parse(text)
              if name is not None]
    formatted = sorted({"{%s%s%s}" % (n, "!" + c if c else "", ":" + f if f else "") for n, f, c in fields if f or c})
    if formatted:
        return [ValidationError("the wording of %(key)r uses %(fields)s: a placeholder is written {name}, "
                                "without a format spec (:...) or conversion (!...)", code="wording_format",
                                params={"key": key, "fields": ", ".join(formatted)})]
    unknown = sorted(used - expected)
    if unknown or any(not n.isidentifier() for n in used):
        return [ValidationError("the wording of %(key)r uses %(unknown)s; it may use only %(expected)s",
                                code="wording_placeholder",
                                params={"key": key, "unknown": ", ".join("{%s}" % u for u in sorted(used - expected) or used),
                                        "expected": ", ".join("{%s}" % e for e in sorted(expected))})]
    return []


class Wording:
    """The wording of one study in the active language: ``w["button.continue"]``.

    ``overrides``: the study's ``wording``; ``consent_text``: the study's own consent text, shown
    as written when it is not the protocol's default (which is shown translated)."""

    def __init__(self, overrides: dict | None = None, consent_text: str | None = None) -> None:
        self.overrides = dict(overrides or {})
        self.consent_text = consent_text
        self._defaults = defaults()
        self._texts: dict[str, str] | None = None

    def __getitem__(self, key: str) -> str:
        return self.texts()[key]

    def texts(self) -> dict[str, str]:
        """Every key's text in the active language (resolved once per language and wording: a
        page reads most of them, and each lookup through the catalogue costs)."""
        if self._texts is None:
            self._texts = _resolved(translation.get_language(), json.dumps(self.overrides, sort_keys=True),
                                    self.consent_text if self.is_overridden("consent.text") else None)
        return self._texts

    def is_overridden(self, key: str) -> bool:
        """Whether the study's own wording stands for ``key`` (an override, or its own consent text)."""
        return key in self.overrides or (key == "consent.text" and bool(self.consent_text)
                                          and self.consent_text != protocol.DEFAULT_CONSENT_TEXT)

    def format(self, key: str, **values) -> str:
        """The text of ``key`` with its placeholders filled in."""
        try:
            return fill(self[key], values)
        except ValueError:  # a stray brace in wording stored before it was checked: the protocol's text
            return fill(str(self._defaults[key]), values)

    def keys(self):
        return self._defaults.keys()

    def tree(self) -> dict:
        """The wording as nested dicts for templates: ``{{ w.button.continue }}``. Shared between
        requests of the same language and wording: do not change it."""
        return _tree(translation.get_language(), json.dumps(self.overrides, sort_keys=True),
                     self.consent_text if self.is_overridden("consent.text") else None)

    # The protocol's composite texts.
    def slider_words(self, field: str) -> str:
        """A slider's two titles as the participant reads them: ``"Displeased – Pleased"``."""
        return f"{self[f'slider.{field}.left']} – {self[f'slider.{field}.right']}"

    def intro(self, part: str, counts: protocol.Protocol) -> tuple[str, list[str]]:
        """The title and paragraphs of the intro of ``part``, with its count and the sliders' words."""
        n_paragraphs = len(protocol.INTROS[part][1])
        sliders = ", ".join(self.slider_words(name) for name, _, _ in protocol.SLIDERS)
        n = protocol.intro_count(part, counts)
        return self[f"intro.{part}.title"], [self.format(f"intro.{part}.{i}", n=n, sliders=sliders)
                                             for i in range(1, n_paragraphs + 1)]

    def debrief_about(self) -> str:
        return self.format("debrief.about", valence=self.slider_words("valence"), arousal=self.slider_words("arousal"))


@lru_cache(maxsize=256)
def _resolved(language: str | None, overrides_json: str, consent_text: str | None) -> dict[str, str]:
    """The texts of a wording in ``language``; the key holds everything they depend on, so a
    changed wording or catalogue language is never served from an older entry."""
    overrides = json.loads(overrides_json)
    with translation.override(language):
        texts = {key: str(default) for key, default in defaults().items()}
    if consent_text:
        texts["consent.text"] = consent_text
    texts.update(overrides)
    return texts


@lru_cache(maxsize=256)
def _tree(language: str | None, overrides_json: str, consent_text: str | None) -> dict:
    tree: dict = {}
    for key, text in _resolved(language, overrides_json, consent_text).items():
        *path, last = key.split(".")
        node = tree
        for name in path:
            node = node.setdefault(name, {})
        node[last] = text
    return tree


def for_study(study) -> Wording:
    return Wording(study.wording, study.consent_text)


def language_of(participant) -> str:
    """The language a participant's pages are shown in: the one recorded at Start, else the
    study's (a participant keeps the language they started in if the study's changes)."""
    code = participant.language or participant.study.language
    return code if code in dict(settings.LANGUAGES) else settings.LANGUAGE_CODE


@contextmanager
def participant_language(participant):
    """Everything inside speaks the participant's language (not the browser's)."""
    with translation.override(language_of(participant)):
        yield
