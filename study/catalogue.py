"""The study's stimuli as the robot layer's catalogue (``robot.catalogue.use_stimuli``).

Registered by ``StudyConfig.ready``: the robot viewer, ``manage.py play`` and the twin view then
find imported stimuli by id, while the robot layer imports nothing from this app.
"""
from __future__ import annotations

from typing import Any

from django.db import DatabaseError

from generator.animation import Animation
from study.models import Stimulus


class StimulusCatalogue:
    """:class:`robot.catalogue.StimulusSource` over the ``Stimulus`` table."""

    def available(self) -> bool:
        try:
            return Stimulus.objects.exists()
        except DatabaseError:  # the table does not exist yet (before migrate)
            return False

    def rows(self, filters: dict[str, str]) -> list[dict[str, Any]]:
        return [{"animation": s.animation, "kind": s.kind, "v_cond": s.v_cond, "a_cond": s.a_cond,
                 "axis": s.axis, "n_frames": s.n_frames, "duration": s.duration}
                for s in Stimulus.objects.filter(**filters).defer("animation_json").order_by("kind", "animation")]

    def get(self, ref: str) -> Animation | None:
        row = Stimulus.objects.filter(animation=ref).first()
        return row.to_animation() if row is not None else None
