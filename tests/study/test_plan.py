"""The randomisation plan: its constraints over many participants, rebuilding, balancing."""
from __future__ import annotations

from collections import Counter

import pytest

from study import protocol
from study.models import Presentation, Stimulus, Trial
from study.plan import Pool, PlanError, check_pool, create_participants, draw_plan, rebuild_plan, start_participant
from tests.study.factories import create_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def stimuli():
    return create_stimuli(n_frames=2)


def test_plans_meet_every_constraint_for_many_participants(stimuli):
    """For 60 participants: A and C share no designed or generated animation; Part B, practice, A's
    and C's generated never overlap; Part B has exactly 2 per cell; sizes are the paper's."""
    pool = Pool.from_database()
    kinds = {s.animation: (s.kind, s.v_cond, s.a_cond) for s in Stimulus.objects.all()}
    p = protocol.Protocol()
    for i in range(60):
        plan = draw_plan(7, f"code{i}", pool, p, {"A": ["designed", "generated"], "C": ["generated", "designed"]})
        assert len(plan["A"]["designed"]) == len(plan["C"]["designed"]) == 9
        assert len(plan["A"]["generated"]) == len(plan["C"]["generated"]) == 9
        assert len(plan["practice"]) == 3 and len(plan["B"]) == 18
        assert not set(plan["A"]["designed"]) & set(plan["C"]["designed"])
        generated = plan["B"] + plan["practice"] + plan["A"]["generated"] + plan["C"]["generated"]
        assert len(set(generated)) == len(generated) == 39
        assert all(kinds[a][0] == "generated" for a in generated)
        assert all(kinds[a][0] == "designed" for a in plan["A"]["designed"] + plan["C"]["designed"])
        cells = Counter(kinds[a][1:] for a in plan["B"])
        assert set(cells.values()) == {2} and len(cells) == 9


def test_part_b_order_is_random_not_by_cell(stimuli):
    """Part B's order is shuffled: across participants the first trial's cell varies."""
    pool = Pool.from_database()
    order = {"A": ["designed", "generated"], "C": ["designed", "generated"]}
    firsts = {draw_plan(7, f"c{i}", pool, protocol.Protocol(), order)["B"][0].split("_")[1:3].__repr__() for i in range(30)}
    assert len(firsts) > 3


def test_same_seed_and_code_give_the_same_plan_and_others_differ(stimuli):
    """A plan is a function of (study seed, participant code): same inputs, same plan."""
    pool = Pool.from_database()
    order = {"A": ["designed", "generated"], "C": ["designed", "generated"]}
    a = draw_plan(1, "abc", pool, protocol.Protocol(), order)
    assert a == draw_plan(1, "abc", pool, protocol.Protocol(), order)
    assert a["B"] != draw_plan(2, "abc", pool, protocol.Protocol(), order)["B"]
    assert a["B"] != draw_plan(1, "abd", pool, protocol.Protocol(), order)["B"]


def test_started_participant_has_stored_rebuildable_plan_with_trials(stimuli):
    """Start stores the plan (rebuildable from seed and code), one presentation per planned
    animation and one trial per Godspeed and rating trial."""
    study = create_study()
    participant = start_participant(create_participants(study, 1)[0])
    assert participant.plan == rebuild_plan(participant)
    assert Presentation.objects.filter(participant=participant).count() == 9 * 4 + 3 + 18
    assert Trial.objects.filter(participant=participant, kind="godspeed").count() == 4
    assert Trial.objects.filter(participant=participant, kind="rating", part="B").count() == 18
    b_order = list(Trial.objects.filter(participant=participant, part="B").order_by("position")
                   .values_list("stimulus__animation", flat=True))
    assert b_order == participant.plan["B"]


def test_starting_twice_does_not_redraw(stimuli):
    """Start is idempotent: a second start keeps the plan and creates no further trials."""
    participant = start_participant(create_participants(create_study(), 1)[0])
    again = start_participant(participant)
    assert again.plan == participant.plan and Trial.objects.filter(participant=participant).count() == 25


def test_set_order_is_balanced_by_counting(stimuli):
    """With 8 participants each of the four (A order, C order) combinations is used exactly twice,
    so designed-first and generated-first are 4 and 4 in each part."""
    study = create_study()
    plans = [start_participant(p).plan for p in create_participants(study, 8)]
    combos = Counter((tuple(p["order"]["A"]), tuple(p["order"]["C"])) for p in plans)
    assert sorted(combos.values()) == [2, 2, 2, 2]
    assert Counter(p["order"]["A"][0] for p in plans) == {"designed": 4, "generated": 4}


def test_study_counts_override_the_protocol(stimuli):
    """A study's counts change the plan's sizes and its steps."""
    study = create_study(counts={"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1})
    plan = start_participant(create_participants(study, 1)[0]).plan
    assert len(plan["A"]["designed"]) == 2 and len(plan["practice"]) == 1 and len(plan["B"]) == 9
    assert sum(1 for s in plan["steps"] if s["kind"] == "rate") == 10


def test_unknown_or_bad_count_is_refused():
    """An unknown protocol count or a non-positive one raises ValueError naming it."""
    with pytest.raises(ValueError, match="unknown protocol count 'trials'"):
        protocol.Protocol.from_overrides({"trials": 3})
    with pytest.raises(ValueError, match="'practice_trials' must be a whole number >= 1"):
        protocol.Protocol.from_overrides({"practice_trials": 0})


def test_too_small_pool_names_the_shortfall():
    """A pool too small for the protocol raises PlanError saying what is missing."""
    pool = Pool(designed=("a",) * 5, generated={("negative", "low"): ("x",)})
    with pytest.raises(PlanError, match="5 designed stimuli imported, the protocol needs 18"):
        check_pool(pool, protocol.Protocol())
