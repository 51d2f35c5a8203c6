"""The study's stimuli as the robot layer's catalogue (``robot.catalogue.use_stimuli``).

Registered by ``StudyConfig.ready``: the robot viewer, ``manage.py play`` and the twin view then
find imported stimuli by id, while the robot layer imports nothing from this app.
"""
from __future__ import annotations

from typing import Any

from django.db import DatabaseError

from robot.animation import Animation
from study.models import LibraryVersion, Stimulus, find_study


class StimulusCatalogue:
    """:class:`robot.catalogue.StimulusSource` over the ``Stimulus`` table."""

    def available(self) -> bool:
        try:
            return Stimulus.objects.exists()
        except DatabaseError:  # the table does not exist yet (before migrate)
            return False

    def _of(self, library: int | None):
        """The designed stimuli and ``library``'s generated ones (default: a new study's version)."""
        return Stimulus.of_library(library if library is not None else LibraryVersion.objects.for_new_study())

    def rows(self, filters: dict[str, str], library: int | None = None) -> list[dict[str, Any]]:
        return [{"animation": s.animation, "kind": s.kind, "v_cond": s.v_cond, "a_cond": s.a_cond,
                 "axis": s.axis, "n_frames": s.n_frames, "duration": s.duration}
                for s in self._of(library).filter(**filters).defer("animation_json").order_by("kind", "animation")]

    def get(self, ref: str, library: int | None = None) -> Animation | None:
        row = self._of(library).filter(animation=ref).first()
        return row.to_animation() if row is not None else None

    def libraries(self) -> list[tuple[int, str]]:
        return list(LibraryVersion.objects.values_list("pk", "label"))

    def study_library(self, study: str, owner: str | None = None) -> int | None:
        return find_study(study, owner).library_id
