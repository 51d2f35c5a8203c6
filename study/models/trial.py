"""What each participant was shown and what they answered."""
from __future__ import annotations

from django.db import models

from study.models.stimulus import Stimulus
from study.models.study import Participant

PART_CHOICES = [("A", "Part A"), ("practice", "Practice"), ("B", "Part B"), ("attention", "Attention check"), ("C", "Part C")]
SET_CHOICES = [("designed", "designed"), ("generated", "generated"), ("", "")]


class Presentation(models.Model):
    """One animation in one participant's plan (``presentations.csv``)."""

    participant = models.ForeignKey(Participant, on_delete=models.CASCADE, related_name="presentations")
    part = models.CharField(max_length=10, choices=PART_CHOICES)
    set = models.CharField(max_length=10, choices=SET_CHOICES, blank=True)
    position = models.PositiveSmallIntegerField(help_text="1-based order within the part (and set).")
    stimulus = models.ForeignKey(Stimulus, on_delete=models.PROTECT, related_name="presentations")

    class Meta:
        ordering = ["participant", "id"]
        constraints = [
            models.UniqueConstraint(fields=["participant", "part", "set", "position"], name="presentation_once"),
        ]


class Trial(models.Model):
    """A Godspeed trial (watch a set of animations, then the questionnaire) or a rating trial
    (one animation: sliders, then the two Likert items). Created when the participant starts.

    Timestamps are the server's (UTC). ``*_touch_ms``: milliseconds from the moment the slider view
    was shown to the first touch of that slider (the browser's clock); ``*_first``: its value then.
    """

    class Kind(models.TextChoices):
        GODSPEED = "godspeed"
        RATING = "rating"

    participant = models.ForeignKey(Participant, on_delete=models.CASCADE, related_name="trials")
    kind = models.CharField(max_length=10, choices=Kind.choices)
    part = models.CharField(max_length=10, choices=PART_CHOICES)
    set = models.CharField(max_length=10, choices=SET_CHOICES, blank=True)
    position = models.PositiveSmallIntegerField(help_text="1-based order within the part.")
    stimulus = models.ForeignKey(Stimulus, on_delete=models.PROTECT, null=True, blank=True, related_name="trials",
                                 help_text="Rating trials: the one animation. Godspeed trials: see Presentation.")
    shown_at = models.DateTimeField(null=True, blank=True)
    rated_at = models.DateTimeField(null=True, blank=True)
    answered_at = models.DateTimeField(null=True, blank=True)
    valence = models.FloatField(null=True, blank=True)
    arousal = models.FloatField(null=True, blank=True)
    dominance = models.FloatField(null=True, blank=True)
    valence_touch_ms = models.PositiveIntegerField(null=True, blank=True)
    arousal_touch_ms = models.PositiveIntegerField(null=True, blank=True)
    dominance_touch_ms = models.PositiveIntegerField(null=True, blank=True)
    valence_first = models.FloatField(null=True, blank=True)
    arousal_first = models.FloatField(null=True, blank=True)
    dominance_first = models.FloatField(null=True, blank=True)
    attention = models.PositiveSmallIntegerField(null=True, blank=True)
    emotion = models.PositiveSmallIntegerField(null=True, blank=True)
    plays_rating = models.PositiveIntegerField(default=0, help_text="Completed plays before the sliders were submitted.")
    plays_likert = models.PositiveIntegerField(default=0, help_text="Further plays on the Likert view.")

    class Meta:
        ordering = ["participant", "id"]
        constraints = [
            models.UniqueConstraint(fields=["participant", "part", "set", "position"], name="trial_once"),
        ]

    def __str__(self) -> str:
        return f"{self.participant.code} {self.part}{'/' + self.set if self.set else ''} #{self.position}"

    # The series' animations when the trial came from study.participant.cache (no query needed).
    series_cache: list[Stimulus] | None = None

    def stimuli(self) -> list[Stimulus]:
        """The animations this trial plays, in order."""
        if self.kind == self.Kind.RATING:
            return [self.stimulus]
        if self.series_cache is not None:
            return list(self.series_cache)
        rows = Presentation.objects.filter(participant=self.participant_id, part=self.part, set=self.set)
        # The frames load only when used (to_animation): a page needs the ids, not 9 x 300 kB.
        return [p.stimulus for p in rows.select_related("stimulus").defer("stimulus__animation_json").order_by("position")]

    def n_stimuli(self) -> int:
        """How many animations this trial plays (one query at most, no rows loaded)."""
        if self.kind == self.Kind.RATING:
            return 1
        if self.series_cache is not None:
            return len(self.series_cache)
        return Presentation.objects.filter(participant=self.participant_id, part=self.part, set=self.set).count()

    def stimulus_at(self, index: int) -> Stimulus | None:
        """The ``index``-th (0-based) animation of this trial without its frames, None if there is
        none: what a play request needs, loaded alone (the load target of issue 6)."""
        if self.kind == self.Kind.RATING:
            return self.stimulus if index == 0 else None
        if index < 0:
            return None
        if self.series_cache is not None:
            return self.series_cache[index] if index < len(self.series_cache) else None
        return (Stimulus.objects.defer("animation_json")
                .filter(presentations__participant=self.participant_id, presentations__part=self.part,
                        presentations__set=self.set, presentations__position=index + 1).first())


class GodspeedAnswer(models.Model):
    """One item of the Godspeed questionnaire after a Godspeed trial (``godspeed.csv``)."""

    trial = models.ForeignKey(Trial, on_delete=models.CASCADE, related_name="godspeed_answers")
    scale = models.CharField(max_length=20)
    item = models.CharField(max_length=40)
    score = models.PositiveSmallIntegerField(help_text="1 = the left word, 5 = the right word.")
    answered_at = models.DateTimeField()

    class Meta:
        ordering = ["trial", "id"]
        constraints = [models.UniqueConstraint(fields=["trial", "scale", "item"], name="godspeed_item_once")]
