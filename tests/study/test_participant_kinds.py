"""Every participant has a kind (participant, preview, bot): run_bots makes bots and keeps out of a
live study, the experimenter previews a study in any language without freezing it or taking a
place, the dashboard marks bots and previews, counts and plots people only, and deletes bots and
previews (never people); the export leaves them out unless asked, with a kind column."""
from __future__ import annotations

import csv
import io
import json
import zipfile

import pytest
from django.core.management import call_command
from django.core.management.base import CommandError
from django.test import Client

from study.experimenter import dashboard, plots
from study.export.responses import export_responses, parse_include
from study.models import OpenLinkSlots, Participant, Play, SetOrderCount, Study, Trial
from study.participant.plan import create_participants, start_participant
from tests.study.conftest import SMALL
from tests.study.experimenter_helpers import answered_participant, login_client
from tests.study.factories import create_stimuli, create_study
from tests.study.helpers import run_to

pytestmark = pytest.mark.django_db

BOT, PREVIEW, PERSON = Participant.Kind.BOT, Participant.Kind.PREVIEW, Participant.Kind.PARTICIPANT


@pytest.fixture
def stimuli():
    return create_stimuli(n_frames=50, n_designed=18, longitudes=range(2))


@pytest.fixture
def study(stimuli):
    return create_study(owner_name="alice")


def of_kind(study: Study, kind: str) -> Participant:
    """A participant of ``kind`` who went through every trial of ``study``."""
    p = answered_participant(study)
    Participant.objects.filter(pk=p.pk).update(kind=kind)
    p.refresh_from_db()
    return p


def read_csv(path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


# --- bots -------------------------------------------------------------------------------

@pytest.mark.django_db(transaction=True)
def test_run_bots_makes_bots_that_freeze_nothing(live_server, stimuli):
    """run_bots' participants are of kind bot; after them the study is not frozen (its wording page
    still saves) and no set-order combination was counted."""
    study = create_study(owner_name="alice", counts=SMALL)
    call_command("run_bots", study=study.name, participants=2, seed=1, base_url=live_server.url)
    assert list(study.participants.values_list("kind", "status")) == [(BOT, "completed")] * 2
    assert sum(SetOrderCount.objects.filter(study=study).values_list("started", flat=True)) == 0
    response = login_client("alice").post(f"/experimenter/{study.name}/wording/", {"language": "de"})
    assert response.status_code == 302
    study.refresh_from_db()
    assert study.language == "de"


@pytest.mark.django_db(transaction=True)
def test_run_bots_refuses_a_study_people_started_unless_told(live_server, stimuli):
    """On a study with a real participant who started, run_bots refuses (creating nothing) and
    says how to run anyway; --into-live-study runs them. A person's link not yet opened is no
    reason to refuse."""
    study = create_study(owner_name="alice", counts=SMALL)
    create_participants(study, 1)  # a link nobody opened
    call_command("run_bots", study=study.name, participants=1, base_url=live_server.url)
    start_participant(create_participants(study, 1)[0])
    with pytest.raises(CommandError, match=r"1 real participant\(s\) who started.*--into-live-study"):
        call_command("run_bots", study=study.name, participants=1, base_url=live_server.url)
    assert study.participants.filter(kind=BOT).count() == 1
    call_command("run_bots", study=study.name, participants=1, base_url=live_server.url, into_live_study=True)
    assert study.participants.filter(kind=BOT, status="completed").count() == 2
    assert study.participants.filter(kind=PERSON).count() == 2


# --- previews ---------------------------------------------------------------------------

@pytest.mark.parametrize("language, words", [("en", "Start"), ("de", "Starten")])
def test_a_preview_opens_in_the_chosen_language(study, language, words):
    """The dashboard's preview button (POST) makes a participant of kind preview in the chosen
    language and sends the experimenter to its link, whose pages speak that language, whatever the
    study's own language is."""
    client = login_client("alice")
    dash = client.get(f"/experimenter/{study.name}/").content.decode()
    assert f'name="language" value="{language}"' in dash and 'id="preview-form"' in dash
    response = client.post(f"/experimenter/{study.name}/preview/", {"language": language})
    preview = study.participants.get()
    assert (preview.kind, preview.language, preview.status) == (PREVIEW, language, "new")
    assert response.status_code == 302 and response["Location"] == f"/p/{preview.code}/"
    page = Client().get(f"/p/{preview.code}/").content.decode()
    assert f'lang="{language}"' in page and words in page
    assert Client().post(f"/p/{preview.code}/start/").status_code == 302
    preview.refresh_from_db()
    assert preview.status == "started" and preview.language == language


def test_preview_is_post_owner_scoped_and_checks_the_language(study):
    """A GET does not make a preview (405), another experimenter's preview of the study is a 404,
    and a language the site does not have is refused; none of them creates a participant."""
    assert login_client("alice").get(f"/experimenter/{study.name}/preview/").status_code == 405
    assert login_client("mallory").post(f"/experimenter/{study.name}/preview/", {"language": "en"}).status_code == 404
    response = login_client("alice").post(f"/experimenter/{study.name}/preview/", {"language": "xx"}, follow=True)
    assert "No preview: choose one of the languages offered" in response.content.decode()
    anonymous = Client().post(f"/experimenter/{study.name}/preview/", {"language": "en"})
    assert anonymous.status_code == 302 and "/login" in anonymous["Location"]
    assert not Participant.objects.exists()


def test_a_started_preview_freezes_nothing(study):
    """A preview that started and answered every trial leaves the language, the wording and the
    attention checks editable, the admin's frozen fields editable, and no combination counted."""
    from django.contrib.admin.sites import site

    from study.wording.forms import field_name

    client = login_client("alice")
    client.post(f"/experimenter/{study.name}/preview/", {"language": "en"})
    preview = study.participants.get()
    start_participant(preview)
    assert sum(SetOrderCount.objects.filter(study=study).values_list("started", flat=True)) == 0
    page = client.get(f"/experimenter/{study.name}/wording/").content.decode()
    assert 'data-testid="frozen"' not in page
    response = client.post(f"/experimenter/{study.name}/wording/",
                           {"language": "de", field_name("button.continue"): "Los"})
    assert response.status_code == 302
    study.refresh_from_db()
    assert study.language == "de" and study.wording == {"button.continue": "Los"}
    assert "seed" not in site._registry[Study].get_readonly_fields(None, study)
    # The same with one person started: frozen.
    start_participant(create_participants(study, 1)[0])
    assert "seed" in site._registry[Study].get_readonly_fields(None, study)
    assert 'data-testid="frozen"' in client.get(f"/experimenter/{study.name}/wording/").content.decode()


def test_previews_and_bots_are_out_of_the_balance(study):
    """Starting previews and bots counts no set-order combination, so the people who start next
    get the four combinations once each, as in a study with no previews."""
    for kind in (PREVIEW, BOT, PREVIEW):
        start_participant(create_participants(study, 1, kind=kind)[0])
    people = [start_participant(p) for p in create_participants(study, 4)]
    orders = {(tuple(p.plan["order"]["A"]), tuple(p.plan["order"]["C"])) for p in people}
    assert len(orders) == 4
    assert sorted(SetOrderCount.objects.filter(study=study).values_list("started", flat=True)) == [1, 1, 1, 1]


def test_a_preview_takes_no_place_of_a_full_open_link(study):
    """With an open link capped at 1, a preview (started) takes no slot: the one arrival still
    gets the last place, and the next is refused as full."""
    from study.online.recruitment import Arrival, JoinRefused, arrive

    Study.objects.filter(pk=study.pk).update(open_link=True, participant_cap=1)
    study.refresh_from_db()
    login_client("alice").post(f"/experimenter/{study.name}/preview/", {"language": "en"})
    start_participant(study.participants.get(kind=PREVIEW))
    person = arrive(study, Arrival("PROLIFIC_PID", "a" * 24, {}))
    assert person.kind == PERSON
    with pytest.raises(JoinRefused):
        arrive(study, Arrival("PROLIFIC_PID", "b" * 24, {}))
    assert OpenLinkSlots.objects.get(study=study).taken == 1


def test_create_participants_refuses_an_unknown_kind(study):
    """A kind that is not participant, preview or bot is refused, naming the kinds."""
    with pytest.raises(ValueError, match="expected one of participant, preview, bot"):
        create_participants(study, 1, kind="robot")


# --- the dashboard ----------------------------------------------------------------------

def test_dashboard_marks_bots_and_previews_and_counts_people(study):
    """Each row names its kind; the status, excluded and flagged counts are of people only, with
    the previews and bots counted apart."""
    person, bot, preview = answered_participant(study, straightline=True), of_kind(study, BOT), of_kind(study, PREVIEW)
    Participant.objects.filter(pk=bot.pk).update(excluded=True, exclusion_reason="bot")
    data = dashboard.study_dashboard(study)
    kinds = {r["participant"]: r["kind"] for r in data["participants"]}
    assert kinds == {person.code: PERSON, bot.code: BOT, preview.code: PREVIEW}
    c = data["counts"]
    assert (c["completed"], c["excluded"], c["flagged"], c["bots"], c["previews"]) == (1, 0, 1, 1, 1)


def test_interim_means_and_plots_leave_out_bots_and_previews(study):
    """Five bots and a preview who finished Part B give no interim means (n = 0), appear in no
    completion or part-time figure; five people do give them."""
    for _ in range(5):
        of_kind(study, BOT)
    of_kind(study, PREVIEW)
    assert plots.interim_means(study)["n"] == 0
    assert plots.completion_times(study) == ([], [])
    assert all(n == 0 for _, n in plots.part_medians(study).values())
    people = [answered_participant(study) for _ in range(5)]
    means = plots.interim_means(study)
    assert means["n"] == 5
    trials = Trial.objects.filter(participant__in=people, part="B")
    expected = sum(t.valence for t in trials if t.stimulus.v_cond == "positive") / trials.filter(stimulus__v_cond="positive").count()
    assert means["valence"]["positive"] == pytest.approx(expected)
    assert len(plots.completion_times(study)[1]) == 5


def test_delete_bots_and_previews_asks_first_and_keeps_people(study):
    """The dashboard links a confirmation page (GET: the counts, deletes nothing); a POST without
    the confirmation deletes nothing (400, says why); with it, every bot and preview goes with their
    trials and plays, and every person stays, started or not."""
    people = [answered_participant(study), start_participant(create_participants(study, 1)[0]),
              create_participants(study, 1)[0]]
    tests = [of_kind(study, BOT), of_kind(study, BOT), of_kind(study, PREVIEW)]
    client = login_client("alice")
    url = f"/experimenter/{study.name}/test-participants/delete/"
    assert f'href="{url}"' in client.get(f"/experimenter/{study.name}/").content.decode()
    page = client.get(url).content.decode()
    assert '<strong id="n-previews">1</strong>' in page and '<strong id="n-bots">2</strong>' in page
    refused = client.post(url, {"kinds": [BOT, PREVIEW]})
    assert refused.status_code == 400 and "tick the box to confirm" in refused.content.decode()
    assert study.participants.count() == 6
    response = client.post(url, {"kinds": [BOT, PREVIEW], "confirm": "on"}, follow=True)
    assert "Deleted 3 previews and bots" in response.content.decode()
    assert set(study.participants.values_list("pk", flat=True)) == {p.pk for p in people}
    assert not Trial.objects.filter(participant_id__in=[p.pk for p in tests]).exists()
    assert not Play.objects.filter(participant_id__in=[p.pk for p in tests]).exists()
    assert Trial.objects.filter(participant=people[0], answered_at__isnull=False).exists()


def test_delete_one_kind_only(study):
    """Ticking bots alone deletes the bots and keeps the previews."""
    bot, preview = of_kind(study, BOT), of_kind(study, PREVIEW)
    login_client("alice").post(f"/experimenter/{study.name}/test-participants/delete/",
                               {"kinds": [BOT], "confirm": "on"})
    assert list(study.participants.values_list("pk", flat=True)) == [preview.pk]
    assert not Participant.objects.filter(pk=bot.pk).exists()


def test_delete_is_owner_scoped_and_needs_csrf_and_a_kind_to_delete(study):
    """Another experimenter gets a 404, a POST without the CSRF token a 403, a kind that is not a
    test kind ("participant") is refused: nothing is deleted in any case."""
    person, bot = answered_participant(study), of_kind(study, BOT)
    url = f"/experimenter/{study.name}/test-participants/delete/"
    assert login_client("mallory").post(url, {"kinds": [BOT], "confirm": "on"}).status_code == 404
    assert login_client("alice", enforce_csrf_checks=True).post(url, {"kinds": [BOT], "confirm": "on"}).status_code == 403
    refused = login_client("alice").post(url, {"kinds": [PERSON], "confirm": "on"})
    assert refused.status_code == 400 and "not one of the available choices" in refused.content.decode()
    assert study.participants.count() == 2


# --- the new-study form -----------------------------------------------------------------

def test_the_new_study_form_has_the_language(stimuli):
    """The new-study form offers the participants' language; the study is created in it; a
    language the site does not have is refused with a message."""
    client = login_client("alice")
    assert 'name="language"' in client.get("/experimenter/new/").content.decode()
    form = {"name": "s-de", "robot_address": "virtual", "seed": "1", "godspeed_animations": "9",
            "practice_trials": "3", "trials_per_cell": "2", "consent_text": "ok", "language": "de"}
    assert client.post("/experimenter/new/", form).status_code == 302
    assert Study.objects.get(name="s-de").language == "de"
    bad = client.post("/experimenter/new/", {**form, "name": "s-xx", "language": "xx"})
    assert bad.status_code == 400 and "Select a valid choice" in bad.content.decode()
    assert not Study.objects.filter(name="s-xx").exists()


# --- the export -------------------------------------------------------------------------

def test_export_holds_people_only_unless_asked(study, tmp_path):
    """export_responses writes people only, with kind = participant; --include bots,preview adds
    the bots and previews (marked), in every file; a word that is not a kind is a CommandError
    that names it, and writes nothing."""
    person, bot, preview = answered_participant(study), of_kind(study, BOT), of_kind(study, PREVIEW)
    call_command("export_responses", study=study.name, out=str(tmp_path / "default"))
    rows = read_csv(tmp_path / "default" / "participants.csv")
    assert [(r["participant"], r["kind"]) for r in rows] == [(person.code, "participant")]
    for name in ("ratings.csv", "godspeed.csv", "presentations.csv", "plays.csv"):
        assert {r["participant"] for r in read_csv(tmp_path / "default" / name)} == {person.code}, name
    call_command("export_responses", study=study.name, out=str(tmp_path / "all"), include="bots,preview")
    rows = read_csv(tmp_path / "all" / "participants.csv")
    assert {r["participant"]: r["kind"] for r in rows} == {person.code: "participant", bot.code: "bot", preview.code: "preview"}
    assert {r["participant"] for r in read_csv(tmp_path / "all" / "ratings.csv")} == {person.code, bot.code, preview.code}
    call_command("export_responses", study=study.name, out=str(tmp_path / "bots"), include="bots")
    assert {r["kind"] for r in read_csv(tmp_path / "bots" / "participants.csv")} == {"participant", "bot"}
    with pytest.raises(CommandError, match="'participants' is not a kind to include"):
        call_command("export_responses", study=study.name, out=str(tmp_path / "bad"), include="bots,participants")
    assert not (tmp_path / "bad").exists()


def test_parse_include_reads_singular_and_plural():
    """"bots,preview", "bot, previews" and "" are read as kinds; an unknown word is a ValueError."""
    assert parse_include("bots,preview") == parse_include(" bot , previews ") == {BOT, PREVIEW}
    assert parse_include("") == parse_include(None) == frozenset()
    with pytest.raises(ValueError, match="'everyone'"):
        parse_include("everyone")


def test_export_zip_leaves_out_bots_and_previews_unless_asked(study):
    """The zip holds people only (participants.csv, plans.json) and says so in the codebook, whose
    kind column is documented; ?include=bots,preview (the dashboard's link) adds them; a bad
    include is a 400 naming it."""
    person, bot, preview = answered_participant(study), of_kind(study, BOT), of_kind(study, PREVIEW)
    client = login_client("alice")
    assert "export.zip?include=bots,preview" in client.get(f"/experimenter/{study.name}/").content.decode()

    def unzip(query: str = "") -> zipfile.ZipFile:
        response = client.get(f"/experimenter/{study.name}/export.zip{query}")
        assert response.status_code == 200
        return zipfile.ZipFile(io.BytesIO(response.content))

    default = unzip()
    assert [r["participant"] for r in csv.DictReader(io.StringIO(default.read("participants.csv").decode()))] == [person.code]
    assert set(json.loads(default.read("plans.json"))["participants"]) == {person.code}
    codebook = list(csv.DictReader(io.StringIO(default.read("codebook.csv").decode())))
    (kind,) = [r for r in codebook if (r["file"], r["column"]) == ("participants.csv", "kind")]
    assert "preview" in kind["coding"] and "--include bots,preview" in kind["meaning"]
    assert "This export holds people only" in default.read("codebook.md").decode()
    everyone = unzip("?include=bots,preview")
    kinds = {r["participant"]: r["kind"] for r in csv.DictReader(io.StringIO(everyone.read("participants.csv").decode()))}
    assert kinds == {person.code: "participant", bot.code: "bot", preview.code: "preview"}
    assert set(json.loads(everyone.read("plans.json"))["participants"]) == set(kinds)
    assert "and bots (kind = bot) and previews (kind = preview)" in everyone.read("codebook.md").decode()
    bad = client.get(f"/experimenter/{study.name}/export.zip?include=all")
    assert bad.status_code == 400 and "'all' is not a kind to include" in bad.content.decode()


def test_analysis_reads_the_export_with_the_kind_column(study, tmp_path):
    """analysis.io reads an export with bots and previews: they are left out, counted by kind and
    each named in the notes; the people are analysed."""
    from analysis.io import load_study_dir

    people = [answered_participant(study) for _ in range(2)]
    bots = [of_kind(study, BOT) for _ in range(2)]
    preview = of_kind(study, PREVIEW)
    export_responses(study, tmp_path, include=frozenset({BOT, PREVIEW}))
    data = load_study_dir(tmp_path)
    assert set(data.participants["participant"]) == {p.code for p in people}
    assert set(data.ratings["participant"]) == {p.code for p in people}
    assert data.left_out == {"bot": 2, "preview": 1}
    assert f"left out {preview.code}: a preview, not a person (kind = preview)" in data.notes
    assert all(f"left out {b.code}: a bot, not a person (kind = bot)" in data.notes for b in bots)


def test_links_page_lists_people_only_and_the_report_names_the_kind(study):
    """The links to hand out are the people's (a preview's or a bot's link is not one); a bot's
    participant page says it is a bot."""
    person, bot = create_participants(study, 1)[0], of_kind(study, BOT)
    client = login_client("alice")
    links = client.get(f"/experimenter/{study.name}/links/?format=csv").content.decode()
    assert person.code in links and bot.code not in links
    page = client.get(f"/experimenter/{study.name}/participant/{bot.code}/").content.decode()
    assert "not a person" in page and 'class="kind-bot"' in page
