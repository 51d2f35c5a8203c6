"""What the language tests share: the compiled catalogues, and a page's text checked against the
English it must not show."""
from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest
from babel.messages.pofile import read_po
from django.conf import settings

from study.wording.catalogues import compile_all

GERMAN_PO = Path(settings.LOCALE_PATHS[0]) / "de" / "LC_MESSAGES" / "django.po"


@pytest.fixture(scope="session", autouse=True)
def compiled_catalogues():
    """The .mo files built from the .po files (the build step), and Django's catalogue cache (and
    the wording resolved from it) emptied so the freshly built ones are read."""
    from django.utils.translation import trans_real

    from study.wording import texts as wording

    compile_all(settings.LOCALE_PATHS[0])
    trans_real._translations = {}
    trans_real._default = None
    wording._resolved.cache_clear()
    wording._tree.cache_clear()


def german_catalogue() -> dict[str, str]:
    """msgid -> msgstr of the German catalogue (plural forms: each form)."""
    with GERMAN_PO.open("rb") as f:
        catalog = read_po(f)
    out = {}
    for m in catalog:
        if not m.id:
            continue
        ids = m.id if isinstance(m.id, (list, tuple)) else [m.id]
        strings = m.string if isinstance(m.string, (list, tuple)) else [m.string]
        for i, msgid in enumerate(ids):
            out[msgid] = strings[min(i, len(strings) - 1)]
    return out


def _fixed_parts(msgid: str) -> list[str]:
    """The literal pieces of a msgid between its placeholders (%(x)s, {x})."""
    return [p.strip() for p in re.split(r"%\(\w+\)[sd]|\{\w+\}", msgid) if len(p.strip()) >= 3]


def english_left(text: str, catalogue: dict[str, str] | None = None) -> list[str]:
    """The English msgids (or their literal pieces) that appear as words in ``text``, leaving out
    those whose German is the same word (e.g. "Dominant")."""
    catalogue = catalogue or german_catalogue()
    found = []
    for msgid, msgstr in catalogue.items():
        if msgstr == msgid:
            continue
        for piece in _fixed_parts(msgid):
            if piece in msgstr:  # the same in both languages (a name, a symbol)
                continue
            if re.search(r"(?<!\w)" + re.escape(piece) + r"(?!\w)", text):
                found.append(piece)
    return found


class _Text(HTMLParser):
    """A page's visible text and the attributes a participant reads (title, alt, aria-label,
    placeholder), without scripts and styles."""

    def __init__(self) -> None:
        super().__init__()
        self.parts: list[str] = []
        self._skip = 0

    def handle_starttag(self, tag, attrs):
        if tag in ("script", "style"):
            self._skip += 1
        for name, value in attrs:
            if name in ("title", "alt", "aria-label", "placeholder") and value:
                self.parts.append(value)

    def handle_endtag(self, tag):
        if tag in ("script", "style"):
            self._skip -= 1

    def handle_data(self, data):
        if not self._skip:
            self.parts.append(data)


def page_text(html: str) -> str:
    parser = _Text()
    parser.feed(html)
    return " ".join(" ".join(parser.parts).split())
