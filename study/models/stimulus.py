"""The animations a participant could be shown, with their provenance (hidden from participants)."""
from __future__ import annotations

from django.db import models

from generator.animation import Animation


class Stimulus(models.Model):
    """One animation: a designed one from the dataset, or a generated one from the library.

    Columns follow ``stimuli.csv`` of the study data format; ``animation_json`` holds the frames
    as the players read them (generator JSON, full precision, so ``sha256`` can be re-checked).
    """

    class Kind(models.TextChoices):
        DESIGNED = "designed"
        GENERATED = "generated"

    animation = models.CharField(max_length=100, unique=True, help_text="Stimulus id, e.g. Happy_4 or gen_neutral_high_LD3_5.")
    kind = models.CharField(max_length=10, choices=Kind.choices)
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

    def __str__(self) -> str:
        return self.animation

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
    stimulus is stored (study.animation_cache), so no server worker encodes 0.2-0.6 MB of frames
    while participants wait; ``sha256`` names the frames it was made from."""

    stimulus = models.OneToOneField(Stimulus, on_delete=models.CASCADE, primary_key=True, related_name="served")
    sha256 = models.CharField(max_length=64)
    body = models.TextField()

    def __str__(self) -> str:
        return f"served {self.stimulus_id}"
