"""The animations a participant could be shown, with their provenance (hidden from participants),
and the library versions the generated ones belong to."""
from __future__ import annotations

from django.db import models
from django.utils import timezone

from generator.library_key import DEFAULT_SAMPLING, full_sampling, library_key
from robot.animation import Animation

STEP_LABELS = {"radius": "steps by radius", "constant": "constant steps"}  # sampling["steps"] -> label words


def library_label(checkpoint: str, sampling: dict | None, imported_at) -> str:
    """E.g. "CVAE 3f2a9c1b… · steps by radius · imported 2026-12-15"."""
    sampling = full_sampling(sampling)
    words = [f"CVAE {checkpoint[:8]}…", STEP_LABELS.get(sampling["steps"], f"steps {sampling['steps']}")]
    # Settings at their current default go unsaid (every new version has them).
    words += [f"{k} {v}" for k, v in sorted(sampling.items()) if k != "steps" and v != DEFAULT_SAMPLING.get(k)]
    return " · ".join([*words, f"imported {imported_at:%Y-%m-%d}"])


class LibraryVersionQuerySet(models.QuerySet):
    def for_new_study(self) -> "LibraryVersion | None":
        """The version a new study gets unless the experimenter picks one: the newest with the
        paper's sampling (a variant such as constant steps is an option, never the default),
        else the newest of any."""
        versions = list(self.order_by("-imported_at", "-pk"))
        paper = [v for v in versions if v.sampling_settings == DEFAULT_SAMPLING]
        return (paper or versions or [None])[0]


class LibraryVersion(models.Model):
    """One import of the generated library: the 216 animations decoded from one checkpoint with one
    set of sampling settings. A study keeps the version it was created with, so importing a new
    checkpoint never changes a running study's stimuli; designed stimuli belong to no version."""

    key = models.CharField(max_length=300, unique=True, editable=False, help_text="library_key(checkpoint, sampling).")
    checkpoint = models.CharField(max_length=64, help_text="SHA-256 of the generator checkpoint.")
    sampling = models.JSONField(default=dict, help_text='Sampling settings, e.g. {"steps": "radius"}.')
    label = models.CharField(max_length=200, help_text="What the experimenter reads when choosing a version.")
    checkpoint_file = models.CharField(max_length=500, blank=True, help_text="The checkpoint's path at import.")
    imported_at = models.DateTimeField(default=timezone.now)

    objects = LibraryVersionQuerySet.as_manager()

    class Meta:
        ordering = ["-imported_at", "-pk"]

    def __str__(self) -> str:
        return self.label

    @property
    def sampling_settings(self) -> dict:
        return full_sampling(self.sampling)

    @property
    def steps(self) -> str:
        return self.sampling_settings["steps"]

    def save(self, *args, **kwargs):
        self.key = library_key(self.checkpoint, self.sampling)
        self.label = self.label or library_label(self.checkpoint, self.sampling, self.imported_at)
        super().save(*args, **kwargs)


class Stimulus(models.Model):
    """One animation: a designed one from the dataset, or a generated one from a library version.

    Columns follow ``stimuli.csv`` of the study data format; ``animation_json`` holds the frames
    as the players read them (generator JSON, full precision, so ``sha256`` can be re-checked).
    """

    class Kind(models.TextChoices):
        DESIGNED = "designed"
        GENERATED = "generated"

    # Generated ids repeat in every library version: unique per version (designed ones: once).
    animation = models.CharField(max_length=100, help_text="Stimulus id, e.g. Happy_4 or gen_neutral_high_LD3_5.")
    kind = models.CharField(max_length=10, choices=Kind.choices)
    library = models.ForeignKey(LibraryVersion, on_delete=models.PROTECT, null=True, blank=True, related_name="stimuli",
                                help_text="Generated: the library version it belongs to; designed: none.")
    glitch_repair = models.BooleanField(
        default=True, help_text="Designed: its frames carry the recording-glitch repairs of generator.repair (false: "
                                "stored as recorded, before the repairs; shown by the library versions before them).")
    source = models.CharField(max_length=100, blank=True, help_text="Designed: the dataset's animation id.")
    v_cond = models.CharField(max_length=10, blank=True)
    a_cond = models.CharField(max_length=10, blank=True)
    c = models.FloatField(null=True, blank=True, help_text="Valence label fed to the decoder.")
    radius = models.FloatField(null=True, blank=True, help_text="Latent sampling radius.")
    axis = models.CharField(max_length=3, blank=True)
    longitude = models.PositiveSmallIntegerField(null=True, blank=True)
    n_frames = models.PositiveIntegerField()
    fps = models.FloatField()
    checkpoint = models.CharField(max_length=64, blank=True, help_text="Generated: SHA-256 of the checkpoint.")
    sha256 = models.CharField(max_length=64, help_text="SHA-256 of the frames as played (Animation.sha256).")
    animation_json = models.TextField(help_text="The animation in the generator's JSON format.")
    imported_at = models.DateTimeField(auto_now=True)

    class Meta:
        ordering = ["kind", "animation"]
        verbose_name_plural = "stimuli"
        indexes = [models.Index(fields=["kind", "v_cond", "a_cond"])]
        constraints = [
            models.UniqueConstraint(fields=["library", "animation"], name="stimulus_once_per_library"),
            # Once per designed set: as recorded (stored before the glitch repairs) and repaired.
            models.UniqueConstraint(fields=["animation", "glitch_repair"], condition=models.Q(library__isnull=True),
                                    name="designed_stimulus_once_per_set"),
            models.CheckConstraint(condition=models.Q(kind="designed", library__isnull=True)
                                   | models.Q(kind="generated", library__isnull=False),
                                   name="generated_stimulus_in_a_library"),
        ]

    def __str__(self) -> str:
        return self.animation

    @classmethod
    def of_library(cls, library: "LibraryVersion | int | None") -> models.QuerySet:
        """The stimuli a study with ``library`` (a version or its pk) can show: the designed set
        the version names (``sampling["designed"]``: repaired, or as recorded for versions imported
        before the repairs; without a version the repaired one) and the version's generated ones."""
        repaired = True
        if library is not None:
            version = library if isinstance(library, LibraryVersion) else LibraryVersion.objects.filter(pk=library).first()
            repaired = version is None or version.sampling_settings["designed"] == "repaired"
        wanted = models.Q(library__isnull=True, glitch_repair=repaired)
        if library is not None:
            wanted |= models.Q(library=library)
        return cls.objects.filter(wanted)

    @property
    def duration(self) -> float:
        """Seconds."""
        return self.n_frames / self.fps

    def to_animation(self) -> Animation:
        return Animation.from_json(self.animation_json, source=f"stimulus {self.animation}")

    @classmethod
    def from_animation(cls, animation: Animation, kind: str, **provenance) -> "Stimulus":
        """An unsaved row for ``animation``; ``provenance`` holds the stimuli.csv columns."""
        return cls(
            animation=animation.id, kind=kind, n_frames=animation.n_frames, fps=float(animation.fps),
            sha256=animation.sha256(), animation_json=animation.to_json(), **provenance,
        )


class ServedAnimation(models.Model):
    """A stimulus' animation as the participant's page gets it: the frames without the stimulus id
    and provenance (a placeholder stands for the id, filled in per position). Encoded once, when the
    stimulus is stored (study.stimuli.served), so no server worker encodes 0.2-0.6 MB of frames
    while participants wait; ``sha256`` names the frames it was made from."""

    stimulus = models.OneToOneField(Stimulus, on_delete=models.CASCADE, primary_key=True, related_name="served")
    sha256 = models.CharField(max_length=64)
    body = models.TextField()

    def __str__(self) -> str:
        return f"served {self.stimulus_id}"
