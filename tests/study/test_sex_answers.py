"""The sex question's answers: "Other" (O) and "Prefer not to say" (N) are separate; the merged
code X of earlier studies stays readable in the model, the codebook, the analysis and the wording."""
from __future__ import annotations

import pandas as pd
import pytest
from django.core.exceptions import ValidationError
from django.test import Client

from analysis.godspeed import SEXES
from analysis.io import SCHEMA
from study import protocol
from study.export.archive import COLUMNS
from study.models import Participant
from study.participant.plan import create_participants, start_participant
from study.wording import texts as wording
from study.wording.forms import StudyWordingForm, field_name
from tests.study.conftest import SMALL
from tests.study.factories import create_study
from tests.study.helpers import advance, run_to, url

pytestmark = pytest.mark.django_db


def at_demographics(study) -> tuple[Client, Participant]:
    participant = start_participant(create_participants(study, 1)[0])
    client = Client()
    run_to(client, participant, "demographics")
    return client, participant


@pytest.mark.parametrize("code", ["O", "N"])
def test_other_and_prefer_not_to_say_are_stored_apart(stimuli, code):
    """The demographics page offers F, M, O and N, and each of O and N is stored as chosen."""
    client, participant = at_demographics(create_study(counts=SMALL))
    page = client.get(url(participant)).content.decode()
    offered = {v for v in ("F", "M", "O", "N", "X") if f'name="sex" value="{v}"' in page}
    assert offered == {"F", "M", "O", "N"}
    assert "Other" in page and "Prefer not to say" in page and "Other / prefer not to say" not in page
    assert advance(client, participant, sex=code).status_code == 302
    participant.refresh_from_db()
    assert participant.sex == code


def test_the_merged_old_code_is_no_longer_accepted_as_an_answer(stimuli):
    """A posted X (the old merged answer) is refused with the page's error; nothing is stored."""
    client, participant = at_demographics(create_study(counts=SMALL))
    response = advance(client, participant, sex="X")
    assert response.status_code == 400 and "sex" in response.context["form"].errors
    participant.refresh_from_db()
    assert participant.sex == "" and participant.current_step["kind"] == "demographics"


def test_an_old_participant_with_x_stays_valid_and_readable(stimuli):
    """A stored X passes the model's validation and reads as the old merged answer."""
    participant = create_participants(create_study(counts=SMALL), 1)[0]
    participant.sex = "X"
    participant.full_clean()
    assert "prefer not to say" in participant.get_sex_display()


def test_the_german_page_names_both_answers(stimuli):
    """In a German study the two answers read "Divers" and "Keine Angabe"."""
    client, participant = at_demographics(create_study(counts=SMALL, language="de"))
    page = client.get(url(participant)).content.decode()
    assert " Divers</label>" in page and " Keine Angabe</label>" in page and "Divers / keine Angabe" not in page


def test_a_studys_override_of_the_old_key_stays_valid_and_is_kept_on_save(stimuli):
    """An override of sex.X made before the split still validates, is kept when the experimenter
    saves the wording page, and is shown nowhere; sex.O and sex.N can be overridden."""
    study = create_study(counts=SMALL, wording={"sex.X": "Anderes / keine Angabe"})
    study.full_clean()
    wording.validate_overrides({"sex.X": "Anderes", "sex.O": "Anderes", "sex.N": "Keine Angabe"})
    form = StudyWordingForm({"language": "en", field_name("sex.O"): "Something else"}, study=study)
    assert form.is_valid(), form.errors
    assert form.cleaned_data["wording"] == {"sex.X": "Anderes / keine Angabe", "sex.O": "Something else"}
    client, participant = at_demographics(study)
    assert "Anderes / keine Angabe" not in client.get(url(participant)).content.decode()
    with pytest.raises(ValidationError, match="sex.Q"):
        wording.validate_overrides({"sex.Q": "?"})


def test_the_codebook_and_the_analysis_read_every_code():
    """The codebook explains F, M, O, N and X; the analysis accepts all five as levels and keeps
    O and N apart in the sex model's levels."""
    explained = COLUMNS["participants.csv"]["sex"][1]
    assert all(f"{c} = " in explained for c in protocol.SEX_CODES)
    assert set(SCHEMA["participants.csv"]["sex"].levels) == set(protocol.SEX_CODES) == set(SEXES)
    assert set(dict(Participant.Sex.choices)) == set(protocol.SEX_CODES)
    frame = pd.DataFrame({"sex": ["O", "N", "F"]})
    assert [s for s in SEXES if (frame["sex"] == s).any()] == ["F", "O", "N"]
