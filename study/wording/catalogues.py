"""The translation catalogues' build step: every ``locale/<lang>/LC_MESSAGES/django.po`` compiled
to the ``.mo`` file Django reads, with Babel (pure Python: no GNU gettext needed on the server).

The ``.po`` files are the source, in the repository; the ``.mo`` files are built (``bin/test``,
``bin/serve`` and ``quickstart`` run ``python manage.py compile_translations``) and never
committed. The same ``.po`` always gives the same bytes; a ``.mo`` already up to date is left as
it is, so concurrent builds (test workers) do not race. Extracting new strings into the ``.po``
files is a translator's step (``python manage.py makemessages``, which needs GNU gettext).
"""
from __future__ import annotations

import io
import os
import re
from dataclasses import dataclass
from pathlib import Path

from babel.messages.mofile import write_mo
from babel.messages.pofile import PoFileError, read_po

CATALOGUE = "django.po"


class TranslationError(ValueError):
    """A catalogue that cannot be compiled: which file, which line, what is wrong."""


@dataclass(frozen=True)
class Compiled:
    po: Path
    mo: Path
    messages: int  # translatable messages in the catalogue
    untranslated: list[str]  # msgids without a translation (shown in English)
    fuzzy: list[str]  # msgids whose translation is marked fuzzy (not used, shown in English)
    written: bool  # False when the .mo was already up to date


def catalogues(locale_dir: str | Path) -> list[Path]:
    """The ``.po`` files under ``locale_dir``, one per language, sorted."""
    return sorted(Path(locale_dir).glob(f"*/LC_MESSAGES/{CATALOGUE}"))


def mo_bytes(po_path: str | Path) -> tuple[bytes, object]:
    """The ``.mo`` of one ``.po`` (and Babel's catalogue). Raises TranslationError naming the file
    and line of a syntax error, or the message whose placeholders do not match its msgid."""
    po_path = Path(po_path)
    try:
        with po_path.open("rb") as f:
            catalog = read_po(f, abort_invalid=True)
    except (PoFileError, UnicodeDecodeError) as exc:
        raise TranslationError(f"{po_path}: {exc}") from None
    checked = {id(message): [str(e) for e in errors] for message, errors in catalog.check()}  # only those with errors
    for message in catalog:
        if not message.id:
            continue
        errors = checked.get(id(message), []) + _placeholder_errors(message)
        if errors:
            where = f"{po_path}:{message.lineno}" if message.lineno else str(po_path)
            raise TranslationError(f"{where}: msgid {_key(message.id)!r}: " + "; ".join(errors))
    buffer = io.BytesIO()
    write_mo(buffer, catalog, use_fuzzy=False)
    return buffer.getvalue(), catalog


def compile_catalogue(po_path: str | Path) -> Compiled:
    """Compile one ``.po`` beside itself (``django.mo``), atomically, only if it changed."""
    po_path = Path(po_path)
    data, catalog = mo_bytes(po_path)
    mo_path = po_path.with_suffix(".mo")
    written = not mo_path.exists() or mo_path.read_bytes() != data
    if written:
        tmp = mo_path.with_name(f".{mo_path.name}.{os.getpid()}.part")
        tmp.write_bytes(data)
        os.replace(tmp, mo_path)
    ids = [m for m in catalog if m.id]
    return Compiled(po=po_path, mo=mo_path, messages=len(ids),
                    untranslated=[_key(m.id) for m in ids if not m.fuzzy and not _translated(m)],
                    fuzzy=[_key(m.id) for m in ids if m.fuzzy], written=written)


def compile_all(locale_dir: str | Path) -> list[Compiled]:
    """Compile every catalogue under ``locale_dir``; raises TranslationError if there is none."""
    found = catalogues(locale_dir)
    if not found:
        raise TranslationError(f"no catalogues ({CATALOGUE}) under {locale_dir}/<language>/LC_MESSAGES/")
    return [compile_catalogue(po) for po in found]


# A placeholder in either style: %(name)s / %(name)d (python-format), {name} (python-brace-format).
_PLACEHOLDER = {"python-format": re.compile(r"%\((\w+)\)[sd]"), "python-brace-format": re.compile(r"\{(\w+)\}")}


def _placeholder_errors(message) -> list[str]:
    """A translation must use exactly its msgid's placeholders (Babel only refuses unknown ones:
    a dropped one, "Seite %(position)s" for "Page %(position)s of %(total)s", loses the total)."""
    ids = message.id if isinstance(message.id, (list, tuple)) else [message.id]
    strings = message.string if isinstance(message.string, (list, tuple)) else [message.string]
    errors = []
    for flag, pattern in _PLACEHOLDER.items():
        if flag not in message.flags:
            continue
        for i, text in enumerate(strings):
            if not text:
                continue
            wanted = set(pattern.findall(ids[min(i, len(ids) - 1)]))
            got = set(pattern.findall(text))
            if got != wanted:
                errors.append(f"translation {i} uses placeholders {sorted(got)}, the msgid {sorted(wanted)}")
    return errors


def _translated(message) -> bool:
    strings = message.string if isinstance(message.string, (list, tuple)) else [message.string]
    return all(strings)


def _key(msgid) -> str:
    return msgid[0] if isinstance(msgid, (list, tuple)) else msgid
