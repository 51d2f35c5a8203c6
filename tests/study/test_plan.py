"""The randomisation plan: its constraints over many participants, rebuilding, balancing."""
from __future__ import annotations

import threading
import time
from collections import Counter

import pytest
from django.db import connection, transaction

from study import protocol
from study.models import Presentation, SetOrderCount, Stimulus, Study, Trial
from study.participant.plan import (ORDERS, Pool, PlanError, check_pool, create_participants, draw_plan, order_counts,
                        rebuild_plan, start_participant)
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


def test_order_counters_count_the_started_participants(stimuli):
    """Each start counts its (A order, C order) combination in the study's counter rows, which
    then agree with the stored plans; a second start of the same participant counts nothing."""
    study = create_study()
    people = [start_participant(p) for p in create_participants(study, 5)]
    start_participant(people[0])
    from_plans = Counter((ORDERS.index(p.plan["order"]["A"]), ORDERS.index(p.plan["order"]["C"])) for p in people)
    assert order_counts(study) == {k: from_plans.get(k, 0) for k in order_counts(study)}
    assert SetOrderCount.objects.filter(study=study).count() == 4 and sum(order_counts(study).values()) == 5


def test_start_reads_no_animation_frames(stimuli):
    """Start needs the stimuli's ids only: no query of it reads their frames (issue 6's load target)."""
    from django.test.utils import CaptureQueriesContext

    participant = create_participants(create_study(), 1)[0]
    with CaptureQueriesContext(connection) as queries:
        start_participant(participant)
    assert len(queries) > 0 and not any("animation_json" in q["sql"] for q in queries)


def test_a_refused_start_counts_nothing(stimuli):
    """A start the pool cannot serve leaves the counters as they were."""
    study = create_study(counts={"trials_per_cell": 50})
    with pytest.raises(PlanError):
        start_participant(create_participants(study, 1)[0])
    assert sum(SetOrderCount.objects.filter(study=study).values_list("started", flat=True)) == 0


def press_start_at_once(people: list) -> tuple[list[threading.Thread], list[dict], list[Exception]]:
    """Each participant presses Start in a thread of its own, all released together; returns the
    running threads and the lists their plans and errors land in."""
    barrier, plans, errors = threading.Barrier(len(people)), [], []

    def press(participant):
        try:
            barrier.wait()
            plans.append(start_participant(participant).plan)
        except Exception as exc:  # reported by the caller
            errors.append(exc)
        finally:
            connection.close()

    threads = [threading.Thread(target=press, args=(p,)) for p in people]
    for t in threads:
        t.start()
    return threads, plans, errors


@pytest.mark.django_db(transaction=True)
def test_simultaneous_starts_are_balanced_without_a_study_lock(stimuli):
    """Eight participants pressing Start at once, while another connection holds the study row
    as an edit of the study does (FOR NO KEY UPDATE, which a study-wide FOR UPDATE lock would
    wait for): every start completes and each of the four combinations is used exactly twice."""
    if connection.vendor != "postgresql":
        pytest.skip("threads on the in-memory SQLite test database share one connection; runs on PostgreSQL")
    study = create_study()
    people = create_participants(study, 8)
    locked, release = threading.Event(), threading.Event()

    def hold_study_row():
        try:
            with transaction.atomic():
                Study.objects.select_for_update(no_key=True).get(pk=study.pk)
                locked.set()
                release.wait(60)
        finally:
            connection.close()

    holder = threading.Thread(target=hold_study_row)
    holder.start()
    assert locked.wait(10)
    threads, plans, errors = press_start_at_once(people)
    deadline = time.monotonic() + 15
    for t in threads:
        t.join(max(0.0, deadline - time.monotonic()))
    finished = sum(not t.is_alive() for t in threads)  # while the study row is still held
    release.set()
    holder.join()
    for t in threads:
        t.join()
    assert finished == len(people) and not errors
    combos = Counter((tuple(p["order"]["A"]), tuple(p["order"]["C"])) for p in plans)
    assert sorted(combos.values()) == [2, 2, 2, 2]


@pytest.mark.django_db(transaction=True)
def test_many_simultaneous_starts_do_not_deadlock(stimuli):
    """Twenty-four participants pressing Start at once (many more than the four counters, so
    starts race for the same counter): every start completes, none with a database error such
    as PostgreSQL's deadlock, and the combinations are used six times each."""
    if connection.vendor != "postgresql":
        pytest.skip("threads on the in-memory SQLite test database share one connection; runs on PostgreSQL")
    study = create_study()
    people = create_participants(study, 24)
    threads, plans, errors = press_start_at_once(people)
    for t in threads:
        t.join(60)
    assert not errors, errors[:3]
    combos = Counter((tuple(p["order"]["A"]), tuple(p["order"]["C"])) for p in plans)
    assert sorted(combos.values()) == [6, 6, 6, 6]
    assert sorted(SetOrderCount.objects.filter(study=study).values_list("started", flat=True)) == [6, 6, 6, 6]


def test_study_counts_override_the_protocol(stimuli):
    """A study's counts change the plan's sizes and its steps."""
    study = create_study(counts={"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1})
    plan = start_participant(create_participants(study, 1)[0]).plan
    assert len(plan["A"]["designed"]) == 2 and len(plan["practice"]) == 1 and len(plan["B"]) == 9
    assert sum(1 for s in plan["steps"] if s["kind"] == "rate") == 10


def test_unknown_or_bad_count_is_refused():
    """An unknown protocol count, a non-positive one or one above MAX_COUNT raises ValueError
    naming it and the range."""
    with pytest.raises(ValueError, match="unknown protocol count 'trials'"):
        protocol.Protocol.from_overrides({"trials": 3})
    with pytest.raises(ValueError, match=f"'practice_trials' must be a whole number from 1 to {protocol.MAX_COUNT}"):
        protocol.Protocol.from_overrides({"practice_trials": 0})
    with pytest.raises(ValueError, match="'trials_per_cell' must be a whole number from 1"):
        protocol.Protocol.from_overrides({"trials_per_cell": protocol.MAX_COUNT + 1})
    assert protocol.Protocol.from_overrides({"trials_per_cell": protocol.MAX_COUNT}).trials_per_cell == protocol.MAX_COUNT


def test_too_small_pool_names_the_shortfall():
    """A pool too small for the protocol raises PlanError saying what is missing."""
    pool = Pool(designed=("a",) * 5, generated={("negative", "low"): ("x",)})
    with pytest.raises(PlanError, match="5 designed stimuli imported, the protocol needs 18"):
        check_pool(pool, protocol.Protocol())


def test_count_limits_accept_exactly_the_counts_a_plan_can_be_drawn_for():
    """``count_errors`` is empty exactly when ``check_pool`` accepts the counts (over random pools
    and counts); each count's limit is reached (at the limit, the others at 1, a plan is drawn;
    one more is refused with a message naming the limit)."""
    import random

    from study.participant.plan import count_errors, count_limits

    rng = random.Random(5)
    cells = [(v, a) for v in protocol.V_CONDS for a in protocol.A_CONDS]
    order = {"A": ["designed", "generated"], "C": ["generated", "designed"]}
    names = ("godspeed_animations", "practice_trials", "trials_per_cell")
    for _ in range(300):
        pool = Pool(tuple(f"d{i}" for i in range(rng.randint(0, 40))),
                    {cell: tuple(f"g{j}_{k}" for k in range(rng.randint(0, 12))) for j, cell in enumerate(cells)})
        counts = protocol.Protocol(rng.randint(1, 12), rng.randint(1, 20), rng.randint(1, 6))
        errors = count_errors(pool, counts)
        try:
            check_pool(pool, counts)
            accepted = True
        except PlanError:
            accepted = False
        assert accepted == (not errors), (pool, counts, errors)
        limits = count_limits(pool)
        for name in names:
            limit = getattr(limits, name)
            ones = {n: 1 for n in names}
            if limit >= 1 and not count_errors(pool, protocol.Protocol(**ones)):
                draw_plan(1, "c", pool, protocol.Protocol(**{**ones, name: limit}), order)  # no PlanError
                assert f"at most {limit} " in count_errors(pool, protocol.Protocol(**{**ones, name: limit + 1}))[name]


def test_count_limits_of_a_full_library():
    """With the paper's library layout (36 designed, 24 generated per cell), the limits are what
    the protocol's arithmetic gives: 18 per Godspeed series (36 designed / 2), 205 practice trials
    (216 - 9 - 2), 23 trials per cell ((216 - 3) // 9 = 23, fewer than the 24 a cell holds)."""
    from study.participant.plan import count_errors, count_limits

    cells = [(v, a) for v in protocol.V_CONDS for a in protocol.A_CONDS]
    pool = Pool(tuple(f"d{i}" for i in range(36)), {cell: tuple(f"g{j}_{k}" for k in range(24)) for j, cell in enumerate(cells)})
    limits = count_limits(pool)
    assert (limits.godspeed_animations, limits.practice_trials, limits.trials_per_cell) == (18, 205, 23)
    assert "at most 23 " in count_errors(pool, protocol.Protocol(1, 1, 24))["trials_per_cell"]
    assert count_errors(pool, protocol.Protocol()) == {}
    assert "Together these counts need 228" in count_errors(pool, protocol.Protocol(9, 3, 23))[None]
