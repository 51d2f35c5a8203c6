"""Every play of an animation, and the lock that lets a robot play one animation at a time."""
from __future__ import annotations

from django.db import models

from study.models.stimulus import Stimulus
from study.models.study import Participant
from study.models.trial import Trial


class Play(models.Model):
    """One play of one animation in a trial, on the virtual Pepper or on a robot.

    ``phase``: which view asked for it (``rating``, ``likert`` or ``watch``); ``index``: position
    within a Godspeed trial's sequence (0 for rating trials). ``ended_at`` stays empty until the
    play ends; ``completed`` says whether it ran to its end, ``reason`` why not.
    """

    participant = models.ForeignKey(Participant, on_delete=models.CASCADE, related_name="plays")
    trial = models.ForeignKey(Trial, on_delete=models.CASCADE, related_name="plays")
    stimulus = models.ForeignKey(Stimulus, on_delete=models.PROTECT, related_name="plays")
    phase = models.CharField(max_length=10)
    index = models.PositiveSmallIntegerField(default=0)
    robot = models.CharField(max_length=200, help_text="'virtual' or the robot's address.")
    started_at = models.DateTimeField()
    ended_at = models.DateTimeField(null=True, blank=True)
    completed = models.BooleanField(default=False)
    reason = models.TextField(blank=True)
    tab_hidden = models.BooleanField(default=False, help_text="The participant's tab was hidden during the play.")

    class Meta:
        ordering = ["participant", "started_at", "id"]
        indexes = [models.Index(fields=["trial", "phase"])]


class RobotLock(models.Model):
    """One row per server-driven robot. A play claims it with one conditional UPDATE (atomic on
    every database, so it holds across gunicorn workers) and releases it when the play ends;
    ``expires_at`` frees a lock whose worker died mid-play."""

    robot = models.CharField(max_length=200, unique=True)
    play = models.ForeignKey(Play, on_delete=models.SET_NULL, null=True, blank=True, related_name="+")
    expires_at = models.DateTimeField(null=True, blank=True)

    def __str__(self) -> str:
        return f"{self.robot} ({'busy' if self.play_id else 'free'})"
