"""The participant's language (issue 16, Languages): every participant-facing string through
Django's translation system, a study's language on every page whatever the browser asks for,
the German catalogue complete and compiled by the build step, a study's own wording of any item
(validated, shown, exported with the codebook), and the language in the export."""
from __future__ import annotations

import csv
import io
import json
import re
import zipfile

import pytest
from babel.messages.pofile import read_po
from django.core.management import CommandError, call_command
from django.test import Client
from django.utils import translation

from study import protocol
from study.export.responses import export_responses
from study.models import Participant, Study
from study.participant.plan import create_participants, start_participant
from study.wording import texts as wording
from study.wording.catalogues import TranslationError, catalogues, compile_all, compile_catalogue, mo_bytes
from study.wording.forms import StudyWordingForm, field_name
from tests.study.conftest import SMALL
from tests.study.experimenter_helpers import login_client
from tests.study.factories import create_study
from tests.study.helpers import advance, answers_for, url
from tests.study.language_helpers import GERMAN_PO, compiled_catalogues, english_left, german_catalogue, page_text

__all__ = ["compiled_catalogues"]  # the session fixture, used by being imported


@pytest.fixture
def german(stimuli):
    return create_study(name="de-study", counts=SMALL, language="de")


def _walk(client: Client, participant: Participant):
    """Every page of the participant's run (welcome ... debrief), as (kind, html)."""
    pages = [("welcome", client.get(url(participant)).content.decode())]
    client.post(f"/p/{participant.code}/start/")
    for _ in range(200):
        participant.refresh_from_db()
        response = client.get(url(participant))
        pages.append((participant.current_step["kind"], response.content.decode()))
        if participant.current_step["kind"] == "debrief":
            return pages
        assert advance(client, participant).status_code == 302
    raise AssertionError("never reached the debrief")


def test_the_german_catalogue_translates_every_message_with_its_placeholders():
    """de/django.po: every message translated, none fuzzy, each translation using exactly the
    placeholders of its msgid (Babel's check, as msgfmt --check does)."""
    with GERMAN_PO.open("rb") as f:
        catalog = read_po(f)
    messages = [m for m in catalog if m.id]
    assert len(messages) > 100
    assert [m.id for m in messages if m.fuzzy] == []
    assert [m.id for m in messages if not all(m.string if isinstance(m.string, tuple) else [m.string])] == []
    assert [(m.id, e) for m, e in catalog.check() if e] == []
    for m in messages:
        ids = m.id if isinstance(m.id, tuple) else (m.id,)
        strings = m.string if isinstance(m.string, tuple) else (m.string,)
        for msgid, msgstr in zip(ids, strings):
            assert set(re.findall(r"\{\w+\}", msgid)) == set(re.findall(r"\{\w+\}", msgstr)), msgid


def test_every_language_but_english_has_a_complete_catalogue():
    """Each language of settings.LANGUAGES other than English has a catalogue under locale/, and
    every catalogue there compiles (placeholders kept) with nothing untranslated or fuzzy."""
    from django.conf import settings

    languages = {code for code, _ in settings.LANGUAGES} - {"en"}
    found = {po.parts[-3] for po in catalogues(settings.LOCALE_PATHS[0])}
    assert languages <= found, f"no catalogue for {sorted(languages - found)}"
    for po in catalogues(settings.LOCALE_PATHS[0]):
        data, catalog = mo_bytes(po)
        assert data and [m.id for m in catalog if m.id and (m.fuzzy or not m.string)] == [], po


def test_every_protocol_string_is_in_the_catalogue_and_shown_in_german():
    """Each wording key's English default is a msgid of the German catalogue, and under German
    it reads differently from the English (or, like "Dominant", the German is the same word)."""
    catalogue = german_catalogue()
    defaults = wording.defaults()
    with translation.override("en"):
        english = {k: str(v) for k, v in defaults.items()}
    with translation.override("de"):
        german = {k: str(v) for k, v in defaults.items()}
    assert [k for k, text in english.items() if text not in catalogue] == []
    assert [k for k in english if german[k] != catalogue[english[k]]] == []
    assert german["godspeed.animacy.dead_alive.left"] == "Tot" and german["button.continue"] == "Weiter"


def test_the_build_step_compiles_the_same_mo_and_leaves_an_up_to_date_one_alone(tmp_path):
    """compile_catalogue writes the .mo that the .po gives, the same bytes every time, and does
    not rewrite a .mo that is already up to date."""
    po = tmp_path / "de" / "LC_MESSAGES" / "django.po"
    po.parent.mkdir(parents=True)
    po.write_bytes(GERMAN_PO.read_bytes())
    first = compile_catalogue(po)
    assert first.written and first.untranslated == [] and first.fuzzy == []
    data = first.mo.read_bytes()
    assert data == mo_bytes(GERMAN_PO)[0]
    again = compile_catalogue(po)
    assert not again.written and again.mo.read_bytes() == data
    assert (GERMAN_PO.with_suffix(".mo")).read_bytes() == data  # what the test session's build made


def test_a_catalogue_with_a_wrong_placeholder_or_a_gap_is_named(tmp_path):
    """A translation that drops a msgid's placeholder is refused, naming file, line and msgid;
    --strict refuses an untranslated message; no catalogue at all is a CommandError."""
    po = tmp_path / "de" / "LC_MESSAGES" / "django.po"
    po.parent.mkdir(parents=True)
    header = 'msgid ""\nmsgstr ""\n"Content-Type: text/plain; charset=UTF-8\\n"\n"Language: de\\n"\n\n'
    po.write_text(header + '#, python-format\nmsgid "Page %(position)s of %(total)s"\nmsgstr "Seite %(position)s"\n',
                  encoding="utf-8")
    with pytest.raises(TranslationError, match=r"django\.po:\d+: msgid 'Page %\(position\)s of %\(total\)s'"):
        compile_all(tmp_path)
    assert not po.with_suffix(".mo").exists()
    po.write_text(header + 'msgid "Welcome"\nmsgstr ""\n', encoding="utf-8")
    with pytest.raises(CommandError, match="(?s)incomplete catalogues.*Welcome"):
        call_command("compile_translations", "--locale-dir", str(tmp_path), "--strict", verbosity=0)
    call_command("compile_translations", "--locale-dir", str(tmp_path), verbosity=0)  # not strict: compiled
    assert po.with_suffix(".mo").exists()
    with pytest.raises(CommandError, match="no catalogues"):
        call_command("compile_translations", "--locale-dir", str(tmp_path / "none"), verbosity=0)


def test_a_german_study_shows_every_page_in_german_and_no_english(german):
    """Welcome to debrief through the test client: each page is <html lang="de">, and none shows
    an English msgid (text, titles, labels) whose German differs; participant.js's words arrive
    in German in the page's JSON element."""
    participant = create_participants(german, 1)[0]
    catalogue = german_catalogue()
    pages = _walk(Client(), participant)
    assert {k for k, _ in pages} >= {"welcome", "consent", "demographics", "intro", "watch", "godspeed", "rate", "likert", "debrief"}
    for kind, html in pages:
        assert '<html lang="de" dir="ltr">' in html, kind
        assert english_left(page_text(html), catalogue) == [], kind
    rate = next(html for kind, html in pages if kind == "rate")
    js = json.loads(re.search(r'<script id="participant-text" type="application/json">(.*?)</script>', rate, re.S).group(1))
    assert js["locked"] == "Spielen Sie die Animation bis zum Ende ab, um die Schieberegler freizugeben."
    assert english_left(" ".join(js.values()), catalogue) == []
    assert "Wie fühlt sich der Roboter?" in rate and "Unzufrieden" in rate
    consent = next(html for kind, html in pages if kind == "consent")
    assert "Wir laden Sie ein, an einer Studie" in consent  # the default consent text, translated


def test_refused_answers_say_why_in_german(german):
    """Errors in the participant's language: the protocol's (tick the box, a slider), Django's
    own field messages, and the views' (an answer for another page)."""
    participant = start_participant(create_participants(german, 1)[0])
    client = Client()
    client.get(url(participant))
    refused = client.post(url(participant), {"step": 0})
    assert refused.status_code == 400
    assert "Bitte setzen Sie das Häkchen, um zuzustimmen, bevor Sie fortfahren." in refused.content.decode()
    advance(client, participant)
    participant.refresh_from_db()
    refused = client.post(url(participant), answers_for(participant, age=12))
    text = page_text(refused.content.decode())
    assert "Bitte prüfen Sie Ihre Antworten:" in text and "18" in text
    assert english_left(text) == [] and "Ensure this value" not in text
    followed = client.post(url(participant), {"step": 99}, follow=True)
    assert "Diese Antwort gehört nicht zu dieser Seite" in followed.content.decode()


def test_the_study_language_wins_over_the_browser_and_a_participant_keeps_theirs(stimuli, tmp_path):
    """An English study ignores a German browser's Accept-Language; a participant who started in
    German keeps German after the study is switched to English, and the export says so."""
    study = create_study(name="en-study", counts=SMALL)
    p_en = create_participants(study, 1)[0]
    html = Client(HTTP_ACCEPT_LANGUAGE="de-DE,de;q=0.9").get(url(p_en)).content.decode()
    assert '<html lang="en"' in html and "Welcome" in html and "Willkommen" not in html
    study.language = "de"
    study.save()
    p_de = start_participant(create_participants(study, 1)[0])
    start_participant(p_en)  # started now: German too
    study.language = "en"
    study.save()
    late = start_participant(create_participants(study, 1)[0])
    assert Client().get(url(p_de)).content.decode().count("Information und Einwilligung") >= 1
    assert "Information and consent" in Client().get(url(late)).content.decode()
    export = export_responses(Study.objects.get(pk=study.pk), tmp_path)
    rows = {r["participant"]: r["language"] for r in csv.DictReader(export["participants.csv"].open(encoding="utf-8"))}
    assert rows == {p_de.code: "de", p_en.code: "de", late.code: "en"}


def test_a_study_override_is_shown_everywhere_the_item_is(german):
    """The study's wording of an item replaces the translation on the page, in the item's error
    message and in the progress line; other items stay translated."""
    german.wording = {"godspeed.animacy.dead_alive.left": "Leblos", "likert.attention": "Das fesselt mich",
                      "slider.valence.left": "Missmutig", "intro.A.title": "Erster Teil", "button.continue": "Weiter →"}
    german.save()
    participant = start_participant(create_participants(german, 1)[0])
    client = Client()
    pages = dict(_walk_kinds(client, participant, {"intro", "godspeed", "rate", "likert"}))
    assert "Erster Teil" in pages["intro"] and "Leblos" in pages["godspeed"] and ">Tot<" not in pages["godspeed"]
    assert "Lebendig" in pages["godspeed"] and "Weiter →" in pages["godspeed"]
    assert "Missmutig" in pages["rate"] and "Das fesselt mich" in pages["likert"]


def _walk_kinds(client, participant, kinds):
    """(kind, html) of the first page of each of ``kinds``; the godspeed page's refusal as well."""
    seen = {}
    for _ in range(200):
        participant.refresh_from_db()
        kind = participant.current_step["kind"]
        if kind in kinds and kind not in seen:
            seen[kind] = client.get(url(participant)).content.decode()
            if kind == "godspeed":
                refused = client.post(url(participant), {"step": participant.step, "trial": answers_for(participant)["trial"]})
                assert "Bitte beantworten Sie Leblos – Lebendig." in refused.content.decode()
        if kinds <= set(seen):
            return seen.items()
        assert advance(client, participant).status_code == 302
    raise AssertionError(f"never saw {kinds - set(seen)}")


@pytest.mark.parametrize("overrides, message", [
    ({"godspeed.animacy.nope.left": "X"}, "'godspeed.animacy.nope.left' is not a wording key"),
    ({"button.continue": "x" * 201}, "'button.continue' has 201 characters; at most 200"),
    ({"intro.A.1": "Zwei Serien von {count} Animationen"}, "'intro.A.1' uses {count}; it may use only {n}"),
    ({"intro.A.1": "Zwei Serien von {n Animationen"}, "'intro.A.1' has a stray brace"),
    ({"likert.emotion": "   "}, "'likert.emotion' must be non-empty text"),
    ({"intro.A.1": "Zwei Serien von {n:s} Animationen"}, "'intro.A.1' uses {n:s}: a placeholder is written {name}"),
    ({"intro.A.1": "Zwei Serien von {n!z} Animationen"}, "'intro.A.1' uses {n!z}: a placeholder is written {name}"),
    ({"intro.A.1": "Zwei Serien von {n!r} Animationen"}, "'intro.A.1' uses {n!r}: a placeholder is written {name}"),
    ({"intro.B.1": "{n:>100000000}"}, "'intro.B.1' uses {n:>100000000}"),
    ({"progress.B": "{position[0]} / {total}"}, "'progress.B' uses {position[0]}"),
    ({"slider.valence.left": "v" * 200, "intro.practice.2": "{sliders}" * 555}, "too large"),
])
def test_an_invalid_override_is_refused_naming_the_key(german, overrides, message):
    """The model's validator refuses an unknown key, an over-long text, a placeholder the
    default does not have, a stray brace and blank text, naming the key."""
    german.wording = overrides
    with pytest.raises(Exception) as exc:
        german.full_clean()
    assert message in str(exc.value)


def test_the_page_size_bound_counts_filled_placeholders_and_names_the_override():
    """An override within its own length is refused when, its placeholders filled in, the
    protocol's wording would exceed MAX_WORDING_CHARS; the error names the override that adds
    the most; the same text with fewer repeats is accepted."""
    from django.core.exceptions import ValidationError

    long_slider = {"slider.valence.left": "v" * 200, "slider.valence.right": "w" * 200}
    wording.validate_overrides({**long_slider, "intro.practice.2": "{sliders} " * 100})
    with pytest.raises(ValidationError) as exc:
        wording.validate_overrides({**long_slider, "intro.practice.2": "{sliders} " * 140, "button.begin": "Go"})
    error = exc.value.error_list[0]
    assert error.code == "wording_page_size" and error.params["key"] == "intro.practice.2"
    assert error.params["total"] > wording.MAX_WORDING_CHARS


def test_wording_stored_before_the_checks_does_not_break_a_page(german):
    """A study whose stored wording has a format spec, a conversion or a stray brace (saved
    before overrides were checked) still shows its pages: the spec is ignored, the text filled
    in plainly, never a 500 or a 100 MB page."""
    Study.objects.filter(pk=german.pk).update(wording={"intro.A.1": "Serien {n:>100000000} / {n!z}",
                                                       "intro.B.1": "Jetzt {n Durchgänge"})
    german.refresh_from_db()
    with translation.override("de"):
        words = wording.for_study(german)
        title, paragraphs = words.intro("A", german.protocol)
        assert paragraphs[0] == f"Serien {german.protocol.godspeed_animations} / {german.protocol.godspeed_animations}"
        _, b = words.intro("B", german.protocol)
        assert "{" not in b[0] and str(german.protocol.rating_trials) in b[0]
    p = start_participant(create_participants(german, 1)[0])
    client = Client()
    for _ in range(40):
        p.refresh_from_db()
        response = client.get(url(p))
        assert response.status_code == 200 and len(response.content) < 200_000
        if p.current_step["kind"] == "intro" and p.current_step["part"] == "A":
            assert "Serien " in response.content.decode()
            break
        assert advance(client, p).status_code == 302
    else:
        raise AssertionError("never reached the intro of Part A")


def test_the_wording_page_saves_language_and_overrides_and_refuses_bad_ones(german):
    """The experimenter's page (linked from the study page): placeholders show the protocol's
    wording in the study's language; a valid post saves language and overrides; an invalid one
    names the field and saves nothing; another experimenter's study is a 404."""
    client = login_client("experimenter")
    detail = client.get(f"/experimenter/{german.name}/").content.decode()
    assert f"/experimenter/{german.name}/wording/" in detail
    page = client.get(f"/experimenter/{german.name}/wording/").content.decode()
    assert 'placeholder="Tot"' in page and 'placeholder="Wie fühlt sich der Roboter?"' in page
    form = {"language": "de", field_name("godspeed.animacy.dead_alive.left"): "Leblos",
            field_name("intro.B.1"): "Jetzt folgen {n} Durchgänge."}
    assert client.post(f"/experimenter/{german.name}/wording/", form).status_code == 302
    german.refresh_from_db()
    assert german.wording == {"godspeed.animacy.dead_alive.left": "Leblos", "intro.B.1": "Jetzt folgen {n} Durchgänge."}
    bad = dict(form, language="en", **{field_name("intro.B.1"): "Jetzt folgen {k} Durchgänge."})
    refused = client.post(f"/experimenter/{german.name}/wording/", bad)
    assert refused.status_code == 400 and "it may use only {n}" in refused.content.decode()
    german.refresh_from_db()
    assert german.language == "de" and german.wording["intro.B.1"] == "Jetzt folgen {n} Durchgänge."
    assert login_client("mallory").get(f"/experimenter/{german.name}/wording/").status_code == 404


def test_language_and_wording_are_frozen_once_a_participant_started(german):
    """After a participant has started, the page shows the wording without a way to save it and
    a post changes nothing (the export's wording.csv must hold for everyone who took part)."""
    german.wording = {"button.begin": "Los"}
    german.save()
    start_participant(create_participants(german, 1)[0])
    client = login_client("experimenter")
    page = client.get(f"/experimenter/{german.name}/wording/").content.decode()
    assert 'data-testid="frozen"' in page and "Save language and wording" not in page and " disabled" in page
    response = client.post(f"/experimenter/{german.name}/wording/",
                           {"language": "en", field_name("button.begin"): "Go"}, follow=True)
    assert "Nothing saved: 1 participant(s)" in response.content.decode()
    german.refresh_from_db()
    assert german.language == "de" and german.wording == {"button.begin": "Los"}


def test_the_wording_form_clears_an_override_left_blank(german):
    """A field emptied on the form removes that override (the protocol's wording returns)."""
    german.wording = {"button.begin": "Los"}
    german.save()
    form = StudyWordingForm({"language": "de", field_name("button.begin"): ""}, study=german)
    assert form.is_valid(), form.errors
    assert form.cleaned_data["wording"] == {}


def test_the_export_keeps_the_wording_read_and_the_codebook_says_so(german):
    """wording.csv: every key in the participants' language with the text they read, the English
    it stands for and whether it is the study's own; the codebook's item rows carry the German
    and the override; protocol.json keeps language and overrides."""
    german.wording = {"godspeed.animacy.dead_alive.left": "Leblos"}
    german.save()
    participant = start_participant(create_participants(german, 1)[0])
    client = Client()
    for _ in range(4):
        advance(client, participant)
    archive = zipfile.ZipFile(io.BytesIO(login_client("experimenter").get(f"/experimenter/{german.name}/export.zip").content))
    rows = {r["key"]: r for r in csv.DictReader(io.StringIO(archive.read("wording.csv").decode("utf-8")))}
    assert set(rows) == set(wording.defaults())
    assert rows["godspeed.animacy.dead_alive.left"] == {
        "key": "godspeed.animacy.dead_alive.left", "language": "de", "text": "Leblos", "english": "Dead",
        "overridden": "true", "protocol_version": protocol.PROTOCOL_VERSION}
    assert rows["godspeed.animacy.dead_alive.right"]["text"] == "Lebendig" and rows["godspeed.animacy.dead_alive.right"]["overridden"] == "false"
    codebook = list(csv.DictReader(io.StringIO(archive.read("codebook.csv").decode("utf-8"))))
    item = next(r for r in codebook if r["column"] == "score (scale=animacy, item=dead_alive)")
    assert item["meaning"].startswith("Godspeed animacy: Dead / Alive")
    assert 'shown in de as "Leblos" / "Lebendig" (the study\'s own wording)' in item["meaning"]
    assert {r["column"] for r in codebook if r["file"] == "wording.csv"} >= {"key", "text", "english", "overridden"}
    assert any(r["file"] == "participants.csv" and r["column"] == "language" for r in codebook)
    assert "1 item(s) use the study's own wording" in archive.read("codebook.md").decode("utf-8")
    document = json.loads(archive.read("protocol.json"))
    assert document["language"] == "de" and document["wording_overrides"] == {"godspeed.animacy.dead_alive.left": "Leblos"}
    assert document["sliders"][0] == ["valence", "Displeased", "Pleased"]  # the protocol's English
    participants = list(csv.DictReader(io.StringIO(archive.read("participants.csv").decode("utf-8"))))
    assert [r["language"] for r in participants] == ["de"]
