"""Online recruitment through an open link, ``/s/<study>/join/`` (issue 16).

An arrival brings the recruiting platform's id in a query parameter the study names
(``Study.id_parameters``: Prolific's ``PROLIFIC_PID``, ``STUDY_ID``, ``SESSION_ID`` by default;
presets in ``study.protocol.RECRUITMENT_PRESETS``). ``read_id`` checks it; ``device_problems``
judges the browser's device check (and refuses crawlers by user agent); ``arrive`` gives the id
its participant:

- the same id again resumes the same participant only for the browser that holds its resume
  cookie (``study.online.resume``) or with the platform's per-session value as it came the first
  time (``protocol.SESSION_PARAMETERS``, e.g. Prolific's ``SESSION_ID``); otherwise it is refused
  as ``started`` with a way to continue that needs more than the id (issue 21). One
  ``ExternalId`` row per (study, id): two simultaneous arrivals with one id race on that unique
  constraint, the loser's transaction rolls back and it is judged as a returning id;
- a new id takes one of the study's ``participant_cap`` slots with one conditional UPDATE of the
  study's ``OpenLinkSlots`` counter (``taken < cap``), in the same transaction as the participant
  (its last statement, so the counter's lock is held only to the commit), so simultaneous
  arrivals never overshoot the cap and a rolled-back arrival takes no slot;
- a link closed to new arrivals (``Study.open_link_closed``) still resumes the ids it has, and
  refuses new ones with JoinRefused("closed"), a polite page in the study's language;
- ``free_abandoned`` marks the study's unfinished open-link participants not heard from for
  ``abandon_after_minutes`` as abandoned and gives their slots back; an arrival that finds the
  study full runs it, and ``free_abandoned_everywhere`` (``manage.py free_abandoned``, for cron)
  runs it for every study, so the export and the dashboard read marks that are current. An
  export only reads.
  An abandoned participant's link no longer continues, and their id does not start again.
"""
from __future__ import annotations

import hmac
from dataclasses import dataclass
from datetime import datetime, timedelta

from django.db import IntegrityError, transaction
from django.db.models import F, Q
from django.utils import timezone
from django.utils.translation import gettext as _

from study import protocol
from study.models import ExternalId, OpenLinkSlots, Participant, Study
from study.models.study import MAX_ABANDON_MINUTES

ARRIVAL_ATTEMPTS = 3  # an arrival that lost the race for its id reads the winner's participant


class JoinRefused(Exception):
    """No participant for this arrival; ``reason`` is a code for programs (``invalid_id``,
    ``full``, ``closed``, ``abandoned``, ``device``, ``started``), ``message`` what the participant is told."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason, self.message = reason, message


@dataclass(frozen=True)
class Arrival:
    """A checked open-link arrival: the id, the parameter it came in, the other parameters."""

    parameter: str
    external_id: str
    parameters: dict[str, str]


def read_id(study: Study, query) -> Arrival:
    """The arrival's id from the query parameters ``query`` (a QueryDict or dict); raises
    JoinRefused("invalid_id") naming the parameter that is missing or malformed."""
    names = list(study.id_parameters)
    first, others = names[0], names[1:]
    value = (query.get(first) or "").strip()
    if not value:
        raise JoinRefused("invalid_id", _("This link is missing your participant id (the “%(name)s” part of the "
                                          "address). Please open the study from the recruiting platform's page "
                                          "again.") % {"name": first})
    if not protocol.id_pattern(first).match(value):
        raise JoinRefused("invalid_id", _("The participant id in this link (“%(name)s”) is not valid. Please open "
                                          "the study from the recruiting platform's page again.") % {"name": first})
    kept = {}
    for name in others:
        other = (query.get(name) or "").strip()
        if other:
            if not protocol.ID_PATTERN.match(other):
                raise JoinRefused("invalid_id", _("The “%(name)s” part of this link is not valid. Please open the "
                                                  "study from the recruiting platform's page again.") % {"name": name})
            kept[name] = other
    return Arrival(first, value, kept)


def is_crawler(user_agent: str) -> bool:
    """True for crawlers, link previewers, scripts and requests without a user agent."""
    return not user_agent.strip() or bool(protocol.CRAWLER_AGENT.search(user_agent))


def device_problems(data, user_agent: str) -> list[tuple[str, str]]:
    """What keeps this browser from showing the robot, as (code, message) pairs; [] when nothing.
    ``data``: the device check's posted fields (study/static/study/device_check.js)."""
    if is_crawler(user_agent):
        return [("crawler", str(protocol.DEVICE_PROBLEMS["crawler"]))]
    if data.get("checked") != "1":
        return [("no_check", str(protocol.DEVICE_PROBLEMS["no_check"]))]
    problems = []
    for code in ("webgl2", "module_worker"):
        if data.get(code) != "true":
            problems.append((code, str(protocol.DEVICE_PROBLEMS[code])))
    try:
        width, height = int(data.get("width", "")), int(data.get("height", ""))
    except ValueError:
        width = height = 0
    min_w, min_h = protocol.MIN_WINDOW
    if width < min_w or height < min_h:
        actual = f"{width} x {height}" if width and height else _("unknown")
        problems.append(("window", str(protocol.DEVICE_PROBLEMS["window"]) % {"width": min_w, "height": min_h,
                                                                                "actual": actual}))
    return problems


def existing(study: Study, external_id: str) -> Participant | None:
    """The participant this id already has in ``study``, else None."""
    return (Participant.objects.select_related("study", "external")
            .filter(study=study, external__external_id=external_id).first())


def started_message() -> str:
    """What a returning id without its credential is told, in the active language."""
    return _("This participant id has started the study already, so this link cannot continue it. To continue, "
             "open your personal participant link, which the study's first page showed you (an address with /p/ "
             "in it), or open the study again from the recruiting platform in the browser where you started.")


def session_matches(participant: Participant, arrival: Arrival) -> bool:
    """True when the first arrival of ``participant``'s id brought a per-session value
    (``protocol.SESSION_PARAMETERS``) and ``arrival`` brings each such value unchanged."""
    first = participant.external.parameters or {}
    names = [n for n in protocol.SESSION_PARAMETERS if first.get(n)]
    return bool(names) and all(_same(str(first[n]), arrival.parameters.get(n, "")) for n in names)


def _same(a: str, b: str) -> bool:
    return hmac.compare_digest(a.encode(), b.encode())  # in constant time: the value is a credential


def _resume(participant: Participant, arrival: Arrival, bound_code: str | None) -> Participant:
    """``participant`` for a returning id with its credential; the credential is checked first,
    so an arrival without it learns nothing more of the participant (not even "abandoned")."""
    if not ((bound_code is not None and _same(bound_code, participant.code)) or session_matches(participant, arrival)):
        raise JoinRefused("started", started_message())
    if participant.abandoned_at is not None:
        raise JoinRefused("abandoned", _("You left this study for too long, so your place was given to someone "
                                         "else. Thank you for your interest."))
    return participant


def free_abandoned(study: Study, now: datetime | None = None) -> int:
    """Mark the study's unfinished open-link participants not heard from for longer than the
    study allows as abandoned, and give their slots back; returns how many. Safe to run at once
    in several requests: a participant is marked (and counted) by one UPDATE only."""
    now = now or timezone.now()
    # Bounded as the field is (MAX_ABANDON_MINUTES): a value stored before the bound existed
    # would put the cutoff before year 1 (OverflowError).
    cutoff = now - timedelta(minutes=min(study.abandon_after_minutes, MAX_ABANDON_MINUTES))
    with transaction.atomic():
        freed = (Participant.objects.filter(study=study, external__isnull=False, abandoned_at__isnull=True)
                 .exclude(status=Participant.Status.COMPLETED)
                 .filter(Q(last_seen_at__lt=cutoff) | Q(last_seen_at__isnull=True, created_at__lt=cutoff))
                 .update(abandoned_at=now))
        if freed:
            OpenLinkSlots.objects.filter(study=study).update(taken=F("taken") - freed)
    return freed


def free_abandoned_everywhere(now: datetime | None = None) -> dict[str, int]:
    """``free_abandoned`` for every study with open-link participants; returns how many each freed
    (by ``owner/name``, the studies that freed none left out)."""
    now = now or timezone.now()
    freed = {}
    for study in Study.objects.filter(external_ids__isnull=False).distinct().select_related("owner").order_by("pk"):
        if n := free_abandoned(study, now):
            freed[f"{study.owner.username}/{study.name}"] = n
    return freed


def _claim_slot(study: Study) -> bool:
    """Take one of the study's slots (one conditional UPDATE); False when none is free.

    The counter row must exist before arrivals race for it: on PostgreSQL an UPDATE does not see
    (nor wait for) a row another arrival inserted and has not committed, and the counter used to
    be made by the first arrival, so a second one found "no row", then saw it committed and was
    told "full" with places left (issue 21). So when the UPDATE takes nothing, the row is made
    with INSERT ... ON CONFLICT DO NOTHING (``ignore_conflicts``; it waits for a conflicting
    insert's commit) and the UPDATE is tried again, now seeing the committed row."""
    claim = OpenLinkSlots.objects.filter(study=study, taken__lt=study.participant_cap)
    if claim.update(taken=F("taken") + 1) == 1:
        return True
    OpenLinkSlots.objects.bulk_create([OpenLinkSlots(study=study, taken=0)], ignore_conflicts=True)
    return claim.update(taken=F("taken") + 1) == 1


def ensure_slots(study: Study) -> None:
    """Make the study's slot counter if it has none (the online settings page does, when the
    link is opened), so that the first arrivals find it."""
    OpenLinkSlots.objects.bulk_create([OpenLinkSlots(study=study, taken=0)], ignore_conflicts=True)


def check_open(study: Study) -> None:
    """Raise JoinRefused("closed") when the study's open link takes no new arrivals."""
    if study.open_link_closed:
        raise JoinRefused("closed", _("Recruitment for this study has ended: it is not taking new participants. "
                                      "Thank you very much for your interest."))


def arrive(study: Study, arrival: Arrival, bound_code: str | None = None) -> Participant:
    """The participant of ``arrival``'s id in ``study``: a new one in a free slot, or the one it
    has when ``bound_code`` (the code this browser's resume cookie names) is its code or the
    arrival brings the id's per-session value. Raises JoinRefused("started") for an id that has
    a participant and neither, JoinRefused("full") past the cap, JoinRefused("abandoned") for an
    abandoned id, JoinRefused("closed") for a new id when the link is closed to new arrivals."""
    found = existing(study, arrival.external_id)
    if found is not None:
        return _resume(found, arrival, bound_code)
    check_open(study)
    for _attempt in range(ARRIVAL_ATTEMPTS):
        try:
            with transaction.atomic():
                participant = Participant.objects.create(study=study)
                ExternalId.objects.create(participant=participant, study=study, parameter=arrival.parameter,
                                          external_id=arrival.external_id, parameters=arrival.parameters)
                # The slot last: the counter's row lock (which every arrival of the study waits
                # for on PostgreSQL) is held only from here to the commit.
                if not _claim_slot(study) and not (free_abandoned(study) and _claim_slot(study)):
                    raise JoinRefused("full", _("This study is full: all places have been taken. Thank you for "
                                                "your interest."))
                return participant
        except IntegrityError:
            # Another arrival with the same id committed first (our insert of the id waited for
            # its transaction): ours rolled back, slot and all; judged as a returning id.
            found = existing(study, arrival.external_id)
            if found is not None:
                return _resume(found, arrival, bound_code)
    raise RuntimeError(f"open link of study {study.name}: no participant after {ARRIVAL_ATTEMPTS} attempts")


def slots(study: Study) -> dict:
    """The open link's state for the experimenter: cap, taken, abandoned, arrivals."""
    taken = OpenLinkSlots.objects.filter(study=study).values_list("taken", flat=True).first() or 0
    arrivals = ExternalId.objects.filter(study=study)
    return {"cap": study.participant_cap, "taken": taken, "arrivals": arrivals.count(), "closed": study.open_link_closed,
            "abandoned": arrivals.filter(participant__abandoned_at__isnull=False).count()}
