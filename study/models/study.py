"""A study (its protocol settings and robot) and its participants."""
from __future__ import annotations

import re
import secrets

from django.conf import settings
from django.core.exceptions import ValidationError
from django.core.validators import MaxLengthValidator, MaxValueValidator, MinValueValidator
from django.db import models

from study import protocol
from study.models.stimulus import LibraryVersion
from study.wording.texts import validate_overrides

# Sane bounds of the integer settings (whatever the database's column would hold): a cap beyond
# any recruiting batch, abandonment within a week (the export computes now - this), a seed that
# every random generator takes.
MAX_PARTICIPANT_CAP = 100_000
MAX_ABANDON_MINUTES = 7 * 24 * 60
MAX_SEED = 2**63 - 1
# Free text of the experimenter's (characters): a consent form of a few pages, a reason of a line.
MAX_CONSENT_LENGTH = 20_000
MAX_REASON_LENGTH = 500

# Unambiguous lower-case letters and digits: codes are read aloud and typed from paper.
CODE_ALPHABET = "abcdefghjkmnpqrstuvwxyz23456789"
CODE_LENGTH = 20  # 31**20 ~ 2**99: not enumerable
COMPLETION_ALPHABET = "ABCDEFGHJKMNPQRSTUVWXYZ23456789"
COMPLETION_LENGTH = 10
ROBOT_ADDRESS_RE = re.compile(r"^(virtual|tcp://[A-Za-z0-9.\-\[\]:]+:\d{1,5})$")


def new_participant_code() -> str:
    return "".join(secrets.choice(CODE_ALPHABET) for _ in range(CODE_LENGTH))


def new_completion_code() -> str:
    return "".join(secrets.choice(COMPLETION_ALPHABET) for _ in range(COMPLETION_LENGTH))


def new_seed() -> int:
    return secrets.randbelow(2**31)


def validate_robot_address(value: str) -> None:
    """'virtual', or tcp://HOST:PORT inside settings.ROBOT_ALLOWED_NETWORKS (study.lab.addresses)."""
    from study.lab.addresses import RobotAddressRefused, resolve_robot_address

    if not ROBOT_ADDRESS_RE.match(value or ""):
        raise ValidationError(
            "%(value)r is not a robot address: expected 'virtual' or 'tcp://HOST:PORT'",
            code="robot_address", params={"value": value},
        )
    try:
        resolve_robot_address(value)
    except RobotAddressRefused as exc:
        raise ValidationError("%(reason)s", code="robot_address_refused", params={"reason": str(exc)}) from None


def validate_study_name(value: str) -> None:
    """Not a fixed segment of the experimenter's routes (study.experimenter.reserved)."""
    from study.experimenter.reserved import reserved_study_names

    if value in reserved_study_names():
        raise ValidationError(
            "%(value)r cannot be a study's name: /experimenter/%(value)s/ is another page "
            "(names taken by the site: %(names)s)", code="reserved_name",
            params={"value": value, "names": ", ".join(sorted(reserved_study_names()))})


def default_id_parameters() -> list[str]:
    return list(protocol.RECRUITMENT_PRESETS["prolific"])


def validate_id_parameters(value) -> None:
    try:
        protocol.check_id_parameters(value)
    except ValueError as exc:
        raise ValidationError(str(exc), code="id_parameters") from None


def validate_completion_url(value: str) -> None:
    if value and not re.match(r"^https?://[^\s]+$", value):
        raise ValidationError("%(value)r is not a completion URL: expected http:// or https:// and no spaces",
                              code="completion_url", params={"value": value})
    if value.count("{") != value.count("{code}") or value.count("}") != value.count("{code}"):
        raise ValidationError("a completion URL may hold '{code}' and no other braces", code="completion_url")


def validate_completion_code(value: str) -> None:
    if value and not re.match(r"^[A-Za-z0-9_-]{1,50}$", value):
        raise ValidationError("a completion code is letters, digits, '-' and '_' only", code="completion_code")


def validate_counts(value: dict) -> None:
    try:
        protocol.Protocol.from_overrides(value)
    except ValueError as exc:
        raise ValidationError(str(exc), code="counts") from None


class Study(models.Model):
    """One run of the protocol: its seed, robot, counts and consent text."""

    # Unique per experimenter, not across them: a name taken by another experimenter must not be
    # refused, or the form would tell who has which study (issue 13).
    name = models.SlugField(max_length=100, validators=[validate_study_name])
    owner = models.ForeignKey(settings.AUTH_USER_MODEL, on_delete=models.PROTECT, related_name="studies")
    seed = models.BigIntegerField(default=new_seed, validators=[MinValueValidator(0), MaxValueValidator(MAX_SEED)],
                                  help_text="Seed of every participant's randomisation plan.")
    robot_address = models.CharField(
        max_length=200, default="virtual", validators=[validate_robot_address],
        help_text="'virtual' (the Pepper in the participant's browser) or 'tcp://HOST:PORT' (NAOqi).",
    )
    counts = models.JSONField(
        default=dict, blank=True, validators=[validate_counts],
        help_text="Overrides of the protocol's counts, e.g. {\"godspeed_animations\": 9}; empty = the paper's.",
    )
    # A validator, not max_length: the bound is the form's, and the column stays as it was (on
    # SQLite a max_length change would rebuild the table).
    consent_text = models.TextField(default=protocol.DEFAULT_CONSENT_TEXT,
                                    validators=[MaxLengthValidator(MAX_CONSENT_LENGTH)])
    language = models.CharField(
        max_length=10, choices=settings.LANGUAGES, default="en",
        help_text="The language of the participant's pages (and of the protocol's wording).",
    )
    wording = models.JSONField(
        default=dict, blank=True, validators=[validate_overrides],
        help_text="The study's own wording of protocol items, by key (study.protocol.wording_defaults), "
                  "e.g. a validated translation of the Godspeed anchors; empty = the protocol's, translated.",
    )
    protocol_version = models.CharField(max_length=50, default=protocol.PROTOCOL_VERSION)
    library = models.ForeignKey(
        LibraryVersion, on_delete=models.PROTECT, null=True, blank=True, related_name="studies",
        help_text="The generated stimuli's library version, kept for the study's life; empty: the newest "
                  "with the paper's sampling when the study is created (or, if none was imported yet, at its first start).",
    )
    created_at = models.DateTimeField(auto_now_add=True)
    # Online recruitment (issue 16; study.online.recruitment): the open link /s/<name>/join/, its cap,
    # the platform's query parameters, abandonment, the completion URL; and attention checks.
    open_link = models.BooleanField(default=False, help_text="Let anyone with /s/<study>/join/ take part, up to the cap.")
    # A state of the open link, not a third value of open_link: a closed link still names this
    # study (one open link per name), so its participants carry on through it.
    open_link_closed = models.BooleanField(
        default=False, verbose_name="closed to new arrivals",
        help_text="Open link only: participants who have arrived carry on through it; new arrivals are told "
                  "politely that recruitment has ended.")
    participant_cap = models.PositiveIntegerField(
        default=0, validators=[MaxValueValidator(MAX_PARTICIPANT_CAP)], help_text="Open-link participants at most (abandoned ones do not count); 0 = the open link is closed.")
    id_parameters = models.JSONField(
        default=default_id_parameters, blank=True, validators=[validate_id_parameters],
        help_text="Query parameters of the open link: the first is the participant's platform id, the others are kept with it.")
    abandon_after_minutes = models.PositiveIntegerField(
        default=120, validators=[MinValueValidator(1), MaxValueValidator(MAX_ABANDON_MINUTES)],
        help_text="An open-link participant not heard from for this long (and not finished) frees their slot.")
    completion_url = models.CharField(
        max_length=500, blank=True, validators=[validate_completion_url],
        help_text="Where the debrief sends participants, '{code}' replaced by the completion code; empty = show the code.")
    completion_code = models.CharField(
        max_length=50, blank=True, validators=[validate_completion_code],
        help_text="The study's completion code (e.g. Prolific's); empty = each participant's own code.")
    attention_checks = models.PositiveSmallIntegerField(
        default=0, validators=[MaxValueValidator(protocol.MAX_ATTENTION_CHECKS)],
        help_text="Instructed-response trials placed in Part B by the plan's seed (0 = none, as in the paper).")

    class Meta:
        ordering = ["name"]
        verbose_name_plural = "studies"
        constraints = [
            models.UniqueConstraint(fields=["owner", "name"], name="study_name_once_per_owner"),
            # /s/<name>/join/ names one study for everyone: two experimenters saving the same name's
            # online settings at once must not both open it (the form's check alone could race).
            models.UniqueConstraint(fields=["name"], condition=models.Q(open_link=True), name="one_open_link_per_name"),
        ]

    def __str__(self) -> str:
        return self.name

    def save(self, *args, **kwargs):
        if self._state.adding and self.library_id is None:
            self.library = LibraryVersion.objects.for_new_study()
        super().save(*args, **kwargs)

    @property
    def protocol(self) -> protocol.Protocol:
        """The protocol with this study's count overrides applied."""
        return protocol.Protocol.from_overrides(self.counts)

    def completion_target(self, participant: "Participant") -> tuple[str, str]:
        """(completion code, URL to send the participant to or '') at the debrief."""
        code = self.completion_code or participant.completion_code
        return code, self.completion_url.replace("{code}", code) if self.completion_url else ""

    def started_participants(self) -> ParticipantQuerySet:
        """The people (not previews, not bots) who have pressed Start: once there is one, the
        study's seed, counts, language and wording are frozen."""
        return self.participants.real().started()

    @property
    def uses_server_robot(self) -> bool:
        """True when the server drives a robot (NAOqi) instead of the browser's virtual Pepper."""
        return self.robot_address != "virtual"


class ParticipantQuerySet(models.QuerySet):
    """Participants by kind: ``real()`` are people taking part (what the data and the study's
    freezes, caps and balancing count); ``test_traffic()`` are bots and previews, test traffic that the
    experimenter may delete and that the export and the analysis leave out by default."""

    def real(self) -> "ParticipantQuerySet":
        return self.filter(kind=Participant.Kind.PARTICIPANT)

    def test_traffic(self) -> "ParticipantQuerySet":
        return self.exclude(kind=Participant.Kind.PARTICIPANT)

    def started(self) -> "ParticipantQuerySet":
        return self.exclude(status=Participant.Status.NEW)


class Participant(models.Model):
    """One participant link. ``step`` indexes ``plan["steps"]``; the plan is drawn at Start.
    ``kind`` says who takes it: a person, the experimenter's preview, or a bot (``run_bots``)."""

    class Kind(models.TextChoices):
        PARTICIPANT = "participant", "participant"
        PREVIEW = "preview", "preview"
        BOT = "bot", "bot"

    class Status(models.TextChoices):
        NEW = "new", "not started"
        STARTED = "started", "in progress"
        COMPLETED = "completed", "completed"

    class Sex(models.TextChoices):
        F = "F", "Female"
        M = "M", "Male"
        O = "O", "Other"
        N = "N", "Prefer not to say"
        X = "X", "Other or prefer not to say (studies before the two were separate answers)"

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="participants")
    kind = models.CharField(
        max_length=12, choices=Kind.choices, default=Kind.PARTICIPANT,
        help_text="participant: a person; preview: the experimenter trying the study; bot: run_bots. Previews and "
                  "bots freeze nothing, count against no cap or balance, and are left out of the export by default.")
    code = models.CharField(max_length=40, unique=True, default=new_participant_code, editable=False)
    completion_code = models.CharField(max_length=20, default=new_completion_code, editable=False)
    plan = models.JSONField(default=dict, blank=True, help_text="The randomisation plan (study.plan).")
    status = models.CharField(max_length=10, choices=Status.choices, default=Status.NEW)
    step = models.PositiveIntegerField(default=0, help_text="Index of the current step in plan['steps'].")
    created_at = models.DateTimeField(auto_now_add=True)
    started_at = models.DateTimeField(null=True, blank=True)
    completed_at = models.DateTimeField(null=True, blank=True)
    last_seen_at = models.DateTimeField(null=True, blank=True, help_text="Last request or heartbeat.")
    consented_at = models.DateTimeField(null=True, blank=True)
    sex = models.CharField(max_length=1, choices=Sex.choices, blank=True)
    age = models.PositiveSmallIntegerField(null=True, blank=True)
    robot_experience = models.PositiveSmallIntegerField(null=True, blank=True, help_text="0-10, self-rated.")
    excluded = models.BooleanField(default=False)
    exclusion_reason = models.TextField(blank=True, validators=[MaxLengthValidator(MAX_REASON_LENGTH)])
    language = models.CharField(max_length=10, blank=True, help_text="The language of the participant's pages, set at Start.")
    abandoned_at = models.DateTimeField(
        null=True, blank=True, help_text="Open link: when the participant was found gone for longer than the study allows "
                                         "(their slot was freed; the link no longer continues).")

    objects = ParticipantQuerySet.as_manager()

    class Meta:
        ordering = ["study", "created_at", "id"]
        indexes = [models.Index(fields=["study", "status"])]

    def __str__(self) -> str:
        return self.code

    @property
    def steps(self) -> list[dict]:
        return self.plan.get("steps", [])

    @property
    def current_step(self) -> dict | None:
        """The step the participant is on (a dict of study.protocol.Step fields), None before Start."""
        steps = self.steps
        return steps[self.step] if self.status != self.Status.NEW and self.step < len(steps) else None


class SetOrderCount(models.Model):
    """How many started participants of a study have one combination of set orders (which set
    comes first in Part A, which in Part C; indexes into ``study.plan.ORDERS``). Starts balance
    the combinations by these counters, each claimed with one conditional UPDATE, so that
    participants starting at once need not queue on a study-wide lock (``study.plan``)."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="set_order_counts")
    order_a = models.PositiveSmallIntegerField()
    order_c = models.PositiveSmallIntegerField()
    started = models.PositiveIntegerField(default=0)

    class Meta:
        constraints = [models.UniqueConstraint(fields=["study", "order_a", "order_c"], name="set_order_count_once")]

    def __str__(self) -> str:
        return f"{self.study}: A {self.order_a}, C {self.order_c}: {self.started}"


def find_study(name: str, owner: str | None = None) -> Study:
    """The study ``name`` (of the experimenter ``owner``, a username, when given): what the
    management commands' ``--study``/``--owner`` name. LookupError says what is missing or which
    owners to choose from when several experimenters have a study of that name."""
    rows = list(Study.objects.filter(name=name, **({"owner__username": owner} if owner else {}))
                .select_related("owner"))
    if len(rows) == 1:
        return rows[0]
    if not rows:
        whose = f" owned by {owner!r}" if owner else ""
        names = ", ".join(sorted(set(Study.objects.values_list("name", flat=True)))) or "none"
        raise LookupError(f"no study named {name!r}{whose} (studies: {names})")
    owners = ", ".join(sorted(r.owner.username for r in rows))
    raise LookupError(f"{len(rows)} studies are named {name!r} (owners: {owners}): give the owner (--owner)")
