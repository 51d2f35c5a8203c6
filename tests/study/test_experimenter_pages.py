"""The experimenter pages that make the admin unnecessary: one vocabulary for where a
participant is, the participant page (plan table, every answer, a CSV), the dashboard's plots."""
from __future__ import annotations

import csv
import io
import statistics
from datetime import timedelta

import pytest
from django.utils import timezone

from study import protocol
from study.experimenter.dashboard import position
from study.experimenter.plots import MIN_INTERIM_N, interim_means, part_medians
from study.models import GodspeedAnswer, Participant, Trial
from study.participant.plan import create_participants, start_participant
from tests.study.experimenter_helpers import answered_participant, login_client
from tests.study.factories import create_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def stimuli():
    return create_stimuli(n_frames=50, n_designed=18, longitudes=range(2))


def test_position_uses_the_participants_words_and_counts_from_one(stimuli):
    """Where a participant is reads as on their own pages ("Part A · series 2 of 2",
    "Part B · trial 4 of 18"), steps count from 1, and a completed participant is "finished"
    with the last step, not "debrief (56/57)"."""
    study = create_study("s1", owner_name="alice")
    fresh = create_participants(study, 1)[0]
    assert position(fresh)["label"] == "not started" and position(fresh)["step"] is None
    p = start_participant(create_participants(study, 1)[0])
    assert position(p)["label"] == "consent" and position(p)["step"] == 1
    p.step = next(i for i, s in enumerate(p.steps) if s["kind"] == "godspeed" and s["part"] == "A" and s["position"] == 2)
    assert position(p)["label"] == "Part A · series 2 of 2 · questionnaire" and position(p)["step"] == p.step + 1
    p.step = next(i for i, s in enumerate(p.steps) if s["kind"] == "rate" and s["part"] == "B" and s["position"] == 4)
    assert position(p)["label"] == "Part B · trial 4 of 18 · sliders"
    p.step = next(i for i, s in enumerate(p.steps) if s["kind"] == "likert" and s["part"] == "practice")
    assert position(p)["label"] == "Practice · trial 1 of 3 · statements"
    done = answered_participant(study)
    pos = position(done)
    assert (pos["label"], pos["kind"], pos["step"], pos["steps"]) == ("finished", "finished", len(done.steps), len(done.steps))


def test_dashboard_rows_and_counts_use_the_status_labels(stimuli):
    """The dashboard's table and its counts name a status the same way ("in progress" for a
    started participant, never "started" in one place and "in progress" in another)."""
    study = create_study("s1", owner_name="alice")
    start_participant(create_participants(study, 1)[0])
    data = login_client("alice").get("/experimenter/s1/dashboard.json").json()
    assert data["participants"][0]["status_label"] == "in progress"
    assert data["status_labels"] == {"new": "not started", "started": "in progress", "completed": "completed"}
    detail = login_client("alice").get(f"/experimenter/s1/participant/{data['participants'][0]['participant']}/")
    assert "in progress" in detail.content.decode() and "consent (step 1 of" in detail.content.decode()


def test_participant_page_shows_the_plan_as_a_table_and_every_answer(stimuli):
    """The participant page lists every planned animation with its part, series or trial and
    conditions (no raw dict), every Godspeed answer per series in the published item order, and
    every rating with its sliders, Likert answers, play counts and time."""
    study = create_study("s1", owner_name="alice")
    p = answered_participant(study)
    page = login_client("alice").get(f"/experimenter/s1/participant/{p.code}/").content.decode()
    assert "{&#x27;version&#x27;" not in page and "'version'" not in page
    plan_table = page[page.index('id="plan"'):page.index("</table>", page.index('id="plan"'))]
    for pr in p.presentations.select_related("stimulus"):
        assert pr.stimulus.animation in plan_table
    assert plan_table.count("<tr>") == 1 + p.presentations.count()
    godspeed = page[page.index('id="godspeed-answers"'):page.index("</table>", page.index('id="godspeed-answers"'))]
    at = 0
    for scale, rows in protocol.GODSPEED_SCALES.items():  # each item once, in the published order
        for _, left, right in rows:
            at = godspeed.index(f"<td>{scale}</td><td>{left} – {right}</td>", at) + 1
    assert godspeed.count('class="score"') == 4 * 11 and "–</td>" not in godspeed
    ratings = page[page.index('id="rating-answers"'):page.index("</table>", page.index('id="rating-answers"'))]
    first = p.trials.get(part="B", position=1)
    assert ratings.count("<tr>") == 1 + 3 + 18 and "Practice trial 1" in ratings and "Part B trial 18" in ratings
    assert f"{first.valence:.2f}" in ratings and f"{first.plays_rating} / {first.plays_likert}" in ratings


def test_participant_csv_holds_every_answer_given_so_far(stimuli):
    """?format=csv gives one row per answer: demographics, 11 Godspeed items per series, 3 sliders
    and 2 Likert items per rating trial (practice included), with the stored values; a participant
    halfway through gets only what they answered."""
    study = create_study("s1", owner_name="alice")
    p = answered_participant(study)
    client = login_client("alice")
    response = client.get(f"/experimenter/s1/participant/{p.code}/?format=csv")
    assert response["Content-Type"].startswith("text/csv") and p.code in response["Content-Disposition"]
    rows = list(csv.DictReader(io.StringIO(response.content.decode())))
    assert len(rows) == 3 + 4 * 11 + (3 + 18) * 5
    trial = p.trials.get(part="B", position=3)
    valence = next(r for r in rows if r["part"] == "B" and r["position"] == "3" and r["item"] == "valence")
    assert float(valence["value"]) == trial.valence and valence["animation"] == trial.stimulus.animation
    answer = GodspeedAnswer.objects.filter(trial__participant=p, trial__part="C").first()
    row = next(r for r in rows if r["part"] == "C" and r["set"] == answer.trial.set and r["item"] == f"{answer.scale}/{answer.item}")
    assert int(row["value"]) == answer.score
    half = start_participant(create_participants(study, 1)[0])
    Trial.objects.filter(participant=half, part="practice", position=1).update(valence=0.25, arousal=0.5, dominance=0.75)
    rows = list(csv.DictReader(io.StringIO(client.get(f"/experimenter/s1/participant/{half.code}/?format=csv").content.decode())))
    assert [(r["item"], r["value"]) for r in rows] == [("valence", "0.25"), ("arousal", "0.5"), ("dominance", "0.75")]


def test_another_experimenter_gets_no_participant_csv_or_plot(stimuli):
    """The CSV and the plots are the owner's only: another experimenter gets a 404."""
    study = create_study("s1", owner_name="alice")
    p = answered_participant(study)
    bob = login_client("bob")
    assert bob.get(f"/experimenter/s1/participant/{p.code}/?format=csv").status_code == 404
    assert bob.get("/experimenter/s1/plots/interim.svg").status_code == 404
    assert login_client("alice").get("/experimenter/s1/plots/nothing.svg").status_code == 404


def test_interim_plot_is_hidden_below_five_participants_and_labelled_interim(stimuli):
    """The interim means are not shown until MIN_INTERIM_N included participants finished Part B;
    then they equal the means of the stored ratings per condition and the plot says INTERIM."""
    study = create_study("s1", owner_name="alice")
    client = login_client("alice")
    for _ in range(MIN_INTERIM_N - 1):
        answered_participant(study)
    excluded = answered_participant(study)
    Participant.objects.filter(pk=excluded.pk).update(excluded=True, exclusion_reason="test")
    svg = client.get("/experimenter/s1/plots/interim.svg")
    assert svg["Content-Type"].startswith("image/svg+xml")
    assert f"({MIN_INTERIM_N - 1} so far)" in svg.content.decode() and "<rect x" not in svg.content.decode()
    answered_participant(study)
    means = interim_means(study)
    trials = Trial.objects.filter(participant__study=study, participant__excluded=False, part="B")
    for v in protocol.V_CONDS:
        assert means["valence"][v] == pytest.approx(statistics.fmean(trials.filter(stimulus__v_cond=v).values_list("valence", flat=True)))
    svg = client.get("/experimenter/s1/plots/interim.svg").content.decode()
    assert f"INTERIM, N = {MIN_INTERIM_N}" in svg and svg.count("<rect x") == 6
    assert f">{means['valence']['negative']:.2f}<" in svg


def test_median_time_per_part_and_completion_plot(stimuli):
    """The median time per part is the median over participants of first trial shown to last
    answer in that part, from those who finished it; the completion plot counts starts and
    completions."""
    study = create_study("s1", owner_name="alice")
    t0 = timezone.now() - timedelta(hours=3)
    people = [answered_participant(study, start=t0 + timedelta(minutes=10 * i), rate_after_s=5 + 10 * i) for i in range(3)]
    start_participant(create_participants(study, 1)[0])  # started, nothing answered: in no median
    medians = part_medians(study)
    expected = []
    for p in people:
        trials = p.trials.filter(part="B")
        expected.append((max(t.answered_at for t in trials) - min(t.shown_at for t in trials)).total_seconds() / 60)
    assert medians["B"][0] == pytest.approx(statistics.median(expected)) and medians["B"][1] == 3
    client = login_client("alice")
    svg = client.get("/experimenter/s1/plots/part-times.svg").content.decode()
    assert f">{medians['B'][0]:.1f}<" in svg and "n = 3" in svg
    completion = client.get("/experimenter/s1/plots/completion.svg").content.decode()
    assert "started (4)" in completion and "completed (3)" in completion


def test_participant_page_and_csv_of_a_study_with_attention_checks(study):
    """In a study with attention checks, a started participant's experimenter page and its CSV
    answer 200 (they once raised KeyError 'attention'); the page lists each answered check
    among the Part B trials where it was shown, passed or failed, and the CSV holds its sliders."""
    from tests.study.helpers import advance, run_to
    from tests.study.test_online import attention_study, client as browser_client, run_all

    attention_study(study, 2)
    p = start_participant(create_participants(study, 1)[0])
    c = browser_client()
    run_to(c, p, "rate", "attention")  # started, no check answered yet
    experimenter = login_client(study.owner.username)
    page = f"/experimenter/{study.name}/participant/{p.code}/"
    assert experimenter.get(page).status_code == 200
    assert experimenter.get(page + "?format=csv").status_code == 200
    run_all(c, p, [1.0, 0.2])
    html = experimenter.get(page).content.decode()
    assert "Attention check 1 (passed)" in html and "Attention check 2 (failed)" in html
    rows = list(csv.DictReader(io.StringIO(experimenter.get(page + "?format=csv").content.decode())))
    checks = [(r["position"], r["item"], r["value"]) for r in rows if r["part"] == "attention"]
    assert ("2", "valence", "0.2") in checks and ("1", "dominance", "1.0") in checks
    # Where it was shown: after the Part B trial the plan placed it behind.
    from study.experimenter.participant_report import rating_rows
    order = [(r["part"], r["position"]) for r in rating_rows(p)]
    after = p.plan["attention"][0]["after"]
    assert order.index(("attention", 1)) == order.index(("B", after)) + 1
