"""The anonymised animation JSON the participant's page fetches: encoded once, when a stimulus is
stored, and kept in each server worker's memory once served.

Every participant fetches every animation of every trial, and a generated animation's body is
0.2-0.6 MB of full-precision frames that take 15-30 ms to encode. Encoding in each worker at its
first fetch of each stimulus was a third of the server's time under load, and half of it while
the participants arrived (bench/load_study.py, issue 6's load target). So ``study.stimuli.importer``
stores the body with the stimulus (``ServedAnimation``), a worker reads it from the database
once, keeps it (``MAX_CACHED`` bodies: the paper's 252 stimuli fit) and puts only the
per-position id in. A stimulus stored some other way is encoded at its first fetch and stored.
Bodies stored before they carried ``times`` stay as they are (the study's stimuli never change
under it): the page then plays them at their recorded frame rate.
"""
from __future__ import annotations

import json
import threading
from functools import lru_cache

from robot.animation import Animation
from robot.safety import play_times
from study.models import ServedAnimation, Stimulus

MAX_CACHED = 256  # all 252 stimuli of the paper's library fit
_ID = "\u0000animation-id\u0000"  # a placeholder that cannot occur in the encoded frames
_fetching = threading.Lock()


def encode(animation_json: str) -> str:
    """The animation JSON without its id (a placeholder) and provenance, with ``times``: each
    frame's seconds from frame 0 on the robot's timeline (``robot.safety.play_times``: the local
    time warp where a stretch is too fast for the robot), so the virtual Pepper plays what a lab
    robot plays."""
    data = json.loads(animation_json)
    data["id"], data["meta"] = _ID, {}  # the conditions and provenance stay hidden
    # Rounded to the microsecond: shorter bodies, and far below any display's frame time.
    data["times"] = [round(float(t), 6) for t in play_times(Animation.from_dict(data))]
    return json.dumps(data, separators=(",", ":"))


def store(stimulus: Stimulus) -> str:
    """Encode ``stimulus`` for the page and store it (study.stimuli.importer, at import); returns the body."""
    body = encode(stimulus.animation_json)
    ServedAnimation.objects.update_or_create(stimulus=stimulus, defaults={"sha256": stimulus.sha256, "body": body})
    return body


@lru_cache(maxsize=MAX_CACHED)
def _body(stimulus_pk: int, sha256: str) -> str:
    # Keyed by the frames' hash too: a stimulus re-imported with other frames is served afresh.
    body = ServedAnimation.objects.filter(stimulus=stimulus_pk, sha256=sha256).values_list("body", flat=True).first()
    if body is None:
        body = store(Stimulus.objects.get(pk=stimulus_pk))
    return body


def anonymised_json(stimulus: Stimulus, index: int) -> bytes:
    """The animation as the virtual Pepper reads it, with id ``animation-{index + 1}`` and no meta."""
    # A worker's threads read a body one at a time: a series' first animation is asked for by many
    # participants at once, and each thread reading it alone multiplied the work.
    with _fetching:
        body = _body(stimulus.pk, stimulus.sha256)
    return body.replace(json.dumps(_ID), json.dumps(f"animation-{index + 1}"), 1).encode()
