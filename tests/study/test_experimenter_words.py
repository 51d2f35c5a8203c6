"""The experimenter pages speak plainly: help texts without the analysis' variable names, a name
field that says it becomes the public link, times a browser can show in local form."""
from __future__ import annotations

import re

import pytest

from tests.study.experimenter_helpers import login_client

pytestmark = pytest.mark.django_db
JARGON = re.compile(r"\b(v_cond|a_cond|id_parameters|abandon_after_minutes|participant_cap|NAOqi cell)\b")


@pytest.mark.parametrize("page", ["new/", "{study}/online/"])
def test_form_help_texts_use_no_variable_names(study, page):
    """The new-study and online forms' labels and help texts name no code variable (v_cond, ...)."""
    client = login_client(study.owner.username)
    html = client.get("/experimenter/" + page.format(study=study.name)).content.decode()
    visible = re.sub(r"<[^>]+>", " ", html)  # text only: field names in the markup are fine
    assert not JARGON.search(visible), JARGON.search(visible)


def test_a_name_that_cannot_be_a_link_is_refused_saying_it_becomes_the_link(study):
    """A study name with spaces is refused with a message that the name becomes the public link."""
    client = login_client(study.owner.username)
    response = client.post("/experimenter/new/", {"name": "my study", "robot_address": "virtual", "seed": "1"})
    assert response.status_code == 400
    assert "becomes the study&#x27;s public link" in response.content.decode()


def test_the_dashboard_table_sorts_and_times_are_local(study):
    """The dashboard's participant table is sortable and the study list's times carry their ISO
    moment for the browser to show in local form (sortable.js, local_time.js on every page)."""
    client = login_client(study.owner.username)
    detail = client.get(f"/experimenter/{study.name}/").content.decode()
    assert '<table data-sortable id="participant-table">' in detail
    assert "site/sortable.js" in detail and "site/local_time.js" in detail
    listing = client.get("/experimenter/").content.decode()
    assert re.search(r'<time datetime="\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d', listing)


def test_every_wording_key_has_a_step_group_and_a_plain_label():
    """No wording key falls in "Other"; every label is words, not the dotted key."""
    from study.wording import groups, texts

    keys = list(texts.defaults())
    assert all(groups.group_of(k) != "Other" for k in keys), [k for k in keys if groups.group_of(k) == "Other"]
    assert sum(len(g.keys) for g in groups.grouped(keys)) == len(keys)
    assert all("." not in groups.label(k) and "_" not in groups.label(k) for k in keys)
    assert groups.label("godspeed.animacy.dead_alive.left") == "animacy: dead / alive, left end"


def test_a_preview_fills_in_the_placeholders_as_a_participant_reads_them():
    """{n}, {part}, {position}, {total} are shown with example values; a stray brace is shown as written."""
    from study.wording.groups import preview

    assert preview("Part {part}, trial {position} of {total}") == "Part B, trial 4 of 18"
    assert preview("Wir zeigen {n} Animationen") == "Wir zeigen 9 Animationen"
    assert preview("a { stray brace") == "a { stray brace"


def test_the_wording_page_groups_the_keys_by_step_and_previews_each_override(study):
    """The wording page shows one group per step, an override's group open with its count, and
    under every field what participants read (the override with example values)."""
    study.wording = {"progress.B": "Teil {part}: Durchgang {position}/{total}"}
    study.save()
    html = login_client(study.owner.username).get(f"/experimenter/{study.name}/wording/").content.decode()
    assert "<strong>Consent page</strong>" in html and "<strong>Progress line (every page)</strong>" in html
    assert "1 of the study's own" in html
    assert "Participants read:</small> <span>Teil B: Durchgang 4/18</span>" in html
    assert html.index("<strong>Consent page</strong>") < html.index("<strong>Debrief (the last page)</strong>")
