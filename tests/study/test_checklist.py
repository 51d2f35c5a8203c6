"""The first-study checklist: eight steps in order, each with its state read from the database
and a link to its page, the first step left to do marked next."""
from __future__ import annotations

import pytest

from study.experimenter.checklist import first_study_steps
from study.models import Participant
from study.participant.plan import create_participants, start_participant
from tests.study.experimenter_helpers import answered_participant, login_client

pytestmark = pytest.mark.django_db
ORDER = ["create", "online", "wording", "preview", "pilot", "launch", "export", "analyse"]


def statuses(study) -> dict[str, str]:
    return {s.key: s.status for s in first_study_steps(study)}


def test_a_new_study_has_the_eight_steps_and_preview_is_next(study):
    """A study just created: created, online and wording optional, preview next, the rest to do."""
    steps = first_study_steps(study)
    assert [s.key for s in steps] == ORDER
    assert statuses(study) == {"create": "done", "online": "optional", "wording": "optional", "preview": "todo",
                               "pilot": "todo", "launch": "todo", "export": "todo", "analyse": "todo"}
    assert [s.key for s in steps if s.next] == ["preview"]
    assert all(s.url.startswith(f"/experimenter/{study.name}/") for s in steps)


def test_the_steps_follow_the_study_as_it_goes(study):
    """A preview marks the preview done (and is no pilot); a completed person makes the pilot
    done and the export ready; two make the analysis ready; more than three started: launched."""
    from study.participant.plan import create_preview

    create_preview(study, "en")
    assert statuses(study)["preview"] == "done" and statuses(study)["pilot"] == "todo"
    answered_participant(study)
    s = statuses(study)
    assert (s["pilot"], s["export"], s["analyse"], s["launch"]) == ("done", "ready", "todo", "todo")
    answered_participant(study)
    for p in create_participants(study, 2):
        start_participant(p)
    s = statuses(study)
    assert (s["analyse"], s["launch"]) == ("ready", "done")
    assert Participant.objects.filter(study=study, kind=Participant.Kind.PREVIEW).count() == 1


def test_online_and_wording_show_what_is_set(study):
    """An open link and a German wording are shown as set, with the platform and the count."""
    study.open_link, study.participant_cap, study.language = True, 30, "de"
    study.wording = {"button.play": "Abspielen"}
    study.save()
    steps = {s.key: s for s in first_study_steps(study)}
    assert steps["online"].status == "done" and "Prolific, 30 places" in steps["online"].state
    assert steps["wording"].status == "done" and "1 text(s)" in steps["wording"].state


def test_the_checklist_page_is_the_owners_only_and_linked_from_the_dashboard(study):
    """The page lists the steps with their states; another experimenter gets a 404."""
    owner = login_client(study.owner.username)
    page = owner.get(f"/experimenter/{study.name}/checklist/").content.decode()
    assert page.count('<li class="') == 8 and 'data-step="preview" data-status="todo"' in page
    assert f'href="/experimenter/{study.name}/checklist/"' in owner.get(f"/experimenter/{study.name}/").content.decode()
    assert login_client("someone-else").get(f"/experimenter/{study.name}/checklist/").status_code == 404
