"""Each participant's randomisation plan: drawn from (study seed, participant code), stored.

The plan says which animations the participant sees in which order (paper, "Stimulus, interface,
and questionnaires"):

- Parts A and C: ``godspeed_animations`` designed and as many generated animations each; A and C
  never share a designed or a generated one.
- Part B: ``trials_per_cell`` generated animations from every v_cond x a_cond cell, shuffled.
- Practice: ``practice_trials`` generated animations.
- The generated animations of Part B, practice, A and C never overlap.
- Which set (designed or generated) comes first in A and in C is balanced across the study's
  participants by counting: a new participant gets the least used of the four combinations
  (counted in ``SetOrderCount`` rows, so simultaneous starts do not queue on one lock).
- Attention checks (optional, ``Study.attention_checks``): instructed-response trials after
  seeded Part B positions, replaying Part B animations (``draw_attention``).

The draw is ``draw_plan(seed, code, pool, protocol, order)``; it is a pure function, so a stored
plan can be rebuilt and checked (``rebuild_plan``). ``start_participant`` draws and stores it,
and creates the participant's presentations and trials, in one transaction.

The generated animations come from the study's library version (``Study.library``) only, so a
library imported later never enters a study's plans.
"""
from __future__ import annotations

import itertools
import random
import time
from dataclasses import dataclass

from django.db import transaction
from django.db.models import F
from django.utils import timezone

from study import protocol as proto
from study.models import LibraryVersion, Participant, Presentation, SetOrderCount, Stimulus, Study, Trial

PLAN_VERSION = 1
ORDERS = [list(p) for p in itertools.permutations(proto.SETS)]  # designed first / generated first


class PlanError(ValueError):
    """The stimulus pool cannot satisfy the protocol's counts."""


@dataclass(frozen=True)
class Pool:
    """The stimulus ids a plan draws from: designed ids, and generated ids per (v_cond, a_cond)."""

    designed: tuple[str, ...]
    generated: dict[tuple[str, str], tuple[str, ...]]

    @classmethod
    def from_database(cls, library: LibraryVersion | int | None = None) -> "Pool":
        """The designed stimuli and the generated ones of ``library`` (a version or its pk; None:
        the version a new study would get)."""
        if library is None:
            library = LibraryVersion.objects.for_new_study()
        designed = tuple(Stimulus.of_library(library).filter(kind="designed").order_by("animation")
                         .values_list("animation", flat=True))
        generated: dict[tuple[str, str], list[str]] = {(v, a): [] for v in proto.V_CONDS for a in proto.A_CONDS}
        rows = (Stimulus.objects.filter(kind="generated", library=library).order_by("animation")
                .values_list("animation", "v_cond", "a_cond")) if library is not None else []
        for animation, v_cond, a_cond in rows:
            if (v_cond, a_cond) not in generated:
                raise PlanError(f"stimulus {animation}: unknown condition v_cond={v_cond!r}, a_cond={a_cond!r}")
            generated[(v_cond, a_cond)].append(animation)
        return cls(designed, {cell: tuple(ids) for cell, ids in generated.items()})


def _rng(seed: int, code: str) -> random.Random:
    # A str seed is hashed with SHA-512 by random.Random (version 2): stable across runs and platforms.
    return random.Random(f"rebl-plan/{PLAN_VERSION}/{seed}/{code}")


def check_pool(pool: Pool, protocol: proto.Protocol) -> None:
    """Raise PlanError naming the shortfall when ``pool`` is too small for ``protocol``."""
    need_designed = 2 * protocol.godspeed_animations
    if len(pool.designed) < need_designed:
        raise PlanError(f"{len(pool.designed)} designed stimuli imported, the protocol needs {need_designed} "
                        "(Parts A and C); run `python manage.py quickstart` or import the dataset")
    for cell, ids in pool.generated.items():
        if len(ids) < protocol.trials_per_cell:
            raise PlanError(f"{len(ids)} generated stimuli for v_cond={cell[0]}, a_cond={cell[1]}; "
                            f"Part B needs {protocol.trials_per_cell} per cell")
    n_generated = sum(len(ids) for ids in pool.generated.values())
    need_generated = generated_needed(protocol)
    if n_generated < need_generated:
        raise PlanError(f"{n_generated} generated stimuli imported, the protocol needs {need_generated} "
                        "(Part B, practice, Parts A and C, without overlap)")


@dataclass(frozen=True)
class CountLimits:
    """The largest value of each count a stimulus pool allows with the other two at their
    smallest (1), as ``check_pool`` checks: Parts A and C draw ``2 x godspeed_animations``
    distinct designed stimuli; Part B draws ``trials_per_cell`` from every v_cond x a_cond cell;
    Part B, the practice and the generated series of A and C draw distinct generated stimuli."""

    godspeed_animations: int
    practice_trials: int
    trials_per_cell: int
    designed: int  # designed stimuli in the pool
    generated: int  # generated stimuli in the pool
    smallest_cell: tuple[str, str, int]  # (v_cond, a_cond, stimuli) of the cell with the fewest


CELLS = len(proto.V_CONDS) * len(proto.A_CONDS)


def generated_needed(protocol: proto.Protocol) -> int:
    """Distinct generated stimuli a plan of ``protocol`` draws: Part B, practice, A's and C's series."""
    return CELLS * protocol.trials_per_cell + protocol.practice_trials + 2 * protocol.godspeed_animations


def count_limits(pool: Pool) -> CountLimits:
    """How far each count can go with ``pool`` (the other two at 1)."""
    n_generated = sum(len(ids) for ids in pool.generated.values())
    cell, ids = min(pool.generated.items(), key=lambda item: (len(item[1]), item[0]))
    return CountLimits(
        godspeed_animations=min(len(pool.designed) // 2, (n_generated - CELLS - 1) // 2),
        practice_trials=n_generated - CELLS - 2,
        trials_per_cell=min(len(ids), (n_generated - 1 - 2) // CELLS),
        designed=len(pool.designed), generated=n_generated, smallest_cell=(*cell, len(ids)),
    )


def count_errors(pool: Pool, protocol: proto.Protocol) -> dict[str | None, str]:
    """What ``pool`` cannot satisfy of ``protocol``: per count beyond its own limit, a message
    naming the limit and why; under ``None``, counts each possible alone but not together.
    Empty exactly when a plan can be drawn (``check_pool`` passes)."""
    limits = count_limits(pool)
    v, a, n_cell = limits.smallest_cell
    why = {
        "godspeed_animations": f"Parts A and C show 2 x this many distinct designed animations "
                               f"({limits.designed} in the library), and their generated series draw from the "
                               f"{limits.generated} generated ones with Part B and the practice",
        "practice_trials": f"the practice, Part B and the generated series of Parts A and C draw distinct "
                           f"animations from the library's {limits.generated} generated ones",
        "trials_per_cell": f"Part B draws this many distinct generated animations from each of the {CELLS} "
                           f"v_cond x a_cond cells; the smallest, v_cond={v}, a_cond={a}, holds {n_cell}",
    }
    errors: dict[str | None, str] = {}
    for name in ("godspeed_animations", "practice_trials", "trials_per_cell"):
        value, limit = getattr(protocol, name), getattr(limits, name)
        if value > limit:
            most = f"at most {limit}" if limit >= 1 else "none possible"
            errors[name] = f"{value} is too many for the stored library: {most} ({why[name]})"
    needed = generated_needed(protocol)
    if not errors and needed > limits.generated:
        errors[None] = (f"Together these counts need {needed} distinct generated animations (Part B "
                        f"{CELLS} x {protocol.trials_per_cell}, practice {protocol.practice_trials}, Parts A "
                        f"and C 2 x {protocol.godspeed_animations}); the library holds {limits.generated}: "
                        "lower one of them.")
    return errors


def draw_attention(seed: int, code: str, part_b: list[str], n: int) -> list[dict]:
    """Where the participant's ``n`` attention checks go: after which Part B trials (distinct
    positions, in order), each playing one of the participant's Part B animations again. Drawn
    from a stream of its own, so a study with checks draws the same Parts A, B and C as without."""
    if n > len(part_b):
        raise PlanError(f"{n} attention checks asked for, but Part B has only {len(part_b)} trials to place them after")
    rng = _rng(seed, code + "/attention")
    after = sorted(rng.sample(range(1, len(part_b) + 1), n))
    return [{"after": a, "animation": animation} for a, animation in zip(after, rng.sample(part_b, n))]


def draw_plan(seed: int, code: str, pool: Pool, protocol: proto.Protocol, order: dict[str, list[str]],
              attention_checks: int = 0) -> dict:
    """The plan of participant ``code`` in a study seeded ``seed``; ``order``: the set order per
    Godspeed part (from ``claim_order``); ``attention_checks``: instructed-response trials placed
    in Part B (``draw_attention``; the plan has an ``attention`` entry only when there are any).
    Same arguments, same plan."""
    check_pool(pool, protocol)
    rng = _rng(seed, code)
    designed = rng.sample(pool.designed, 2 * protocol.godspeed_animations)
    part_b: list[str] = []
    for cell in sorted(pool.generated):
        part_b += rng.sample(pool.generated[cell], protocol.trials_per_cell)
    rng.shuffle(part_b)
    taken = set(part_b)
    rest = [a for cell in sorted(pool.generated) for a in pool.generated[cell] if a not in taken]
    others = rng.sample(rest, protocol.practice_trials + 2 * protocol.godspeed_animations)
    n = protocol.godspeed_animations
    practice, gen_a, gen_c = others[: protocol.practice_trials], others[protocol.practice_trials:][:n], others[protocol.practice_trials + n:]
    attention = draw_attention(seed, code, part_b, attention_checks) if attention_checks else []
    plan = {
        "version": PLAN_VERSION,
        "protocol": protocol.as_dict(),
        "seed": seed,
        "code": code,
        "order": {part: list(order[part]) for part in ("A", "C")},
        "A": {"designed": designed[:n], "generated": gen_a},
        "C": {"designed": designed[n:], "generated": gen_c},
        "practice": practice,
        "B": part_b,
        "steps": protocol.steps(order, [c["after"] for c in attention]),
    }
    if attention:
        plan["attention"] = attention
    return plan


CLAIM_RETRY_S = 0.005  # how long a start waits to read the counts again when all it could take are held
COMBINATIONS = [(a, c) for a in range(len(ORDERS)) for c in range(len(ORDERS))]  # (A order, C order)


def order_counts(study: Study) -> dict[tuple[int, int], int]:
    """Started participants of ``study`` per (A order, C order) combination (``ORDERS`` indexes);
    makes the study's counter rows on its first start."""
    rows = SetOrderCount.objects.filter(study=study).values_list("order_a", "order_c", "started")
    counts = {(a, c): n for a, c, n in rows}
    if len(counts) < len(COMBINATIONS):
        SetOrderCount.objects.bulk_create([SetOrderCount(study=study, order_a=a, order_c=c)
                                           for a, c in COMBINATIONS if (a, c) not in counts], ignore_conflicts=True)
        counts = {(a, c): n for a, c, n in rows.all()}
    return counts


def claim_order(study: Study, code: str) -> dict[str, list[str]]:
    """The set order for A and C that the fewest started participants of ``study`` have (ties
    broken by the participant's own seeded draw), so the four combinations stay balanced; counts
    the participant in. Call it in the start's transaction: the count rolls back with the start.

    No study-wide lock, and no waiting on a counter another open start holds: a start takes a
    least used counter that no other start holds (``SELECT ... FOR UPDATE SKIP LOCKED``; a held
    one is as good as counted already), increments it, and holds it until its transaction ends;
    when every least used counter is held, it reads the counts again a moment later. (Waiting on
    a held counter instead deadlocks on PostgreSQL: an UPDATE that waited and then found the
    counter changed keeps the lock it waited for while it goes on to another counter.) On SQLite,
    where a start's transaction holds the one writer lock, there is nothing to skip."""
    while True:
        counts = order_counts(study)
        fewest = min(counts.values())
        candidates = sorted(k for k, v in counts.items() if v == fewest)
        first = _rng(study.seed, code + "/order").choice(candidates)
        for a, c in [first, *(k for k in candidates if k != first)]:
            free = (SetOrderCount.objects.select_for_update(skip_locked=True, no_key=True)
                    .filter(study=study, order_a=a, order_c=c, started=fewest).values_list("pk", flat=True).first())
            if free is not None:
                SetOrderCount.objects.filter(pk=free).update(started=F("started") + 1)
                return {"A": ORDERS[a], "C": ORDERS[c]}
        time.sleep(CLAIM_RETRY_S)


def peek_order(study: Study, code: str) -> dict[str, list[str]]:
    """The set order ``claim_order`` would give now, without counting the participant: a preview
    or a bot takes its place in no balance (the study's people alone are balanced)."""
    counts = order_counts(study)
    fewest = min(counts.values())
    a, c = _rng(study.seed, code + "/order").choice(sorted(k for k, v in counts.items() if v == fewest))
    return {"A": ORDERS[a], "C": ORDERS[c]}


def rebuild_plan(participant: Participant, pool: Pool | None = None) -> dict:
    """Draw the participant's plan again from the study seed, the code and the stored order."""
    stored = participant.plan
    protocol = proto.Protocol(**stored["protocol"]) if stored else participant.study.protocol
    study = participant.study
    return draw_plan(study.seed, participant.code, pool or Pool.from_database(study.library_id), protocol, stored["order"],
                     len(stored.get("attention", [])))


def presentations_of(plan: dict) -> list[tuple[str, str, int, str]]:
    """(part, set, position, animation) for every animation of ``plan``, in the order shown."""
    rows = []
    for part in ("A", "C"):
        for set_ in plan["order"][part]:
            rows += [(part, set_, i, a) for i, a in enumerate(plan[part][set_], start=1)]
    rows += [("practice", "", i, a) for i, a in enumerate(plan["practice"], start=1)]
    rows += [("B", "", i, a) for i, a in enumerate(plan["B"], start=1)]
    return rows


def study_library(study_pk: int) -> Study:
    """The study, with its library version fixed: a study created before any library was imported
    takes the one a new study would get now, at its first start (nobody has seen its stimuli yet)."""
    study = Study.objects.get(pk=study_pk)
    if study.library_id is None:
        default = LibraryVersion.objects.for_new_study()
        if default is not None:
            # Conditional: of two first starts at once, both keep the one that was set first.
            Study.objects.filter(pk=study_pk, library__isnull=True).update(library=default)
            study = Study.objects.get(pk=study_pk)
    return study


def start_participant(participant: Participant) -> Participant:
    """Draw and store the plan, create the presentations and trials, mark the participant started.
    Idempotent: a participant already started is returned unchanged."""
    study = study_library(participant.study_id)
    pool = Pool.from_database(study.library_id)
    with transaction.atomic():
        # Lock the participant's row only (a double click on Start waits here and finds it started).
        participant = Participant.objects.select_for_update().get(pk=participant.pk)
        if participant.status != Participant.Status.NEW:
            return participant
        check_pool(pool, study.protocol)  # before a combination is counted
        if study.attention_checks > study.protocol.rating_trials:
            raise PlanError(f"{study.attention_checks} attention checks, but Part B has only "
                            f"{study.protocol.rating_trials} trials")
        real = participant.kind == Participant.Kind.PARTICIPANT
        order = (claim_order if real else peek_order)(study, participant.code)
        plan = draw_plan(study.seed, participant.code, pool, study.protocol, order, study.attention_checks)
        # Ids only: the frames of ~60 animations would be ~20 MB read for nothing (issue 6's load target).
        stimuli = {s.animation: s for s in Stimulus.of_library(study.library_id).only("pk", "animation")
                   .filter(animation__in=[r[3] for r in presentations_of(plan)])}
        Presentation.objects.bulk_create(
            Presentation(participant=participant, part=part, set=set_, position=pos, stimulus=stimuli[a])
            for part, set_, pos, a in presentations_of(plan)
        )
        trials = [Trial(participant=participant, kind=Trial.Kind.GODSPEED, part=part, set=set_, position=pos)
                  for part in ("A", "C") for pos, set_ in enumerate(plan["order"][part], start=1)]
        trials += [Trial(participant=participant, kind=Trial.Kind.RATING, part=part, set="", position=pos,
                         stimulus=stimuli[a])
                   for part in ("practice", "B") for pos, a in enumerate(plan[part], start=1)]
        # Attention checks are trials (with their answers) but not presentations: presentations.csv
        # lists the parts of the export format only.
        trials += [Trial(participant=participant, kind=Trial.Kind.RATING, part="attention", set="", position=pos,
                         stimulus=stimuli[check["animation"]])
                   for pos, check in enumerate(plan.get("attention", []), start=1)]
        Trial.objects.bulk_create(trials)
        participant.plan = plan
        participant.status = Participant.Status.STARTED
        participant.step = 0
        participant.started_at = participant.last_seen_at = timezone.now()
        # The participant keeps it if the study's changes; a preview keeps the one it was opened in.
        participant.language = (participant.language if not real and participant.language else study.language)
        participant.save(update_fields=["plan", "status", "step", "started_at", "last_seen_at", "language"])
    return participant


def create_participants(study: Study, n: int, kind: str = Participant.Kind.PARTICIPANT) -> list[Participant]:
    """``n`` new participant links of ``study`` (their plans are drawn when they press Start), of
    ``kind`` (``Participant.Kind``: people by default; ``bot`` for run_bots)."""
    if n < 1:
        raise ValueError(f"number of participants must be >= 1, got {n}")
    if kind not in Participant.Kind.values:
        raise ValueError(f"participant kind {kind!r}: expected one of {', '.join(Participant.Kind.values)}")
    return [Participant.objects.create(study=study, kind=kind) for _ in range(n)]


def create_preview(study: Study, language: str) -> Participant:
    """A preview of ``study`` for its experimenter, in ``language`` (one of settings.LANGUAGES):
    a participant of kind ``preview`` that freezes nothing and counts against no cap or balance."""
    from django.conf import settings

    if language not in dict(settings.LANGUAGES):
        raise ValueError(f"preview language {language!r}: expected one of {', '.join(dict(settings.LANGUAGES))}")
    return Participant.objects.create(study=study, kind=Participant.Kind.PREVIEW, language=language)
