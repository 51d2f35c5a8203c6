"""Open-link recruitment: the platform's id of each arrival (personal data, stored apart from the
answers) and the counter that keeps a study's open link within its cap."""
from __future__ import annotations

from django.db import models

from study.models.study import Participant, Study


class ExternalId(models.Model):
    """The recruiting platform's id of one open-link participant (e.g. Prolific's ``PROLIFIC_PID``).

    Personal data: it can name a person on the platform. It lives in this table only, never beside
    the answers; the default export leaves it out (``export_responses --with-external-ids`` adds
    ``external_ids.csv`` for payment reconciliation). One row per (study, id): the same id coming
    back resumes the same participant. ``parameters`` holds the link's other configured query
    parameters (e.g. ``STUDY_ID``, ``SESSION_ID``) as they came with the first arrival.
    """

    participant = models.OneToOneField(Participant, on_delete=models.CASCADE, related_name="external")
    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="external_ids")
    parameter = models.CharField(max_length=40, help_text="The query parameter the id came in, e.g. PROLIFIC_PID.")
    external_id = models.CharField(max_length=100)
    parameters = models.JSONField(default=dict, blank=True)
    arrived_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["study", "arrived_at", "id"]
        constraints = [models.UniqueConstraint(fields=["study", "external_id"], name="external_id_once")]

    def __str__(self) -> str:
        return f"{self.study}: {self.parameter} (participant {self.participant_id})"


class OpenLinkSlots(models.Model):
    """How many of a study's open-link slots are taken (arrivals not abandoned). An arrival takes
    one with a single conditional UPDATE (``taken < cap``), atomic on every database, so
    simultaneous arrivals never overshoot the cap; an abandonment gives it back."""

    study = models.OneToOneField(Study, on_delete=models.CASCADE, primary_key=True, related_name="open_link_slots")
    taken = models.PositiveIntegerField(default=0)

    def __str__(self) -> str:
        return f"{self.study}: {self.taken} taken"
