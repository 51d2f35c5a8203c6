"""The anonymised animation JSON the participant's page fetches, encoded once per process.

Encoding an animation's ~30,000 floats as JSON costs tens of milliseconds, and every participant
fetches every animation of every trial: under load that was most of the server's time
(bench/load_study.py). Stimuli never change once a participant has been shown them
(``study.stimuli`` refuses to), so each worker keeps the encoded body of the stimuli it served
(``MAX_CACHED`` of them, ~0.1-0.4 MB each) and only puts the per-position id in.
"""
from __future__ import annotations

import json
from functools import lru_cache

from study.models import Stimulus

MAX_CACHED = 256  # all 252 stimuli of the paper's library fit
_ID = "\u0000animation-id\u0000"  # a placeholder that cannot occur in the encoded frames


@lru_cache(maxsize=MAX_CACHED)
def _encoded(stimulus_pk: int, sha256: str) -> str:
    # Keyed by the frames' hash too: a stimulus re-imported with other frames is encoded afresh.
    data = json.loads(Stimulus.objects.values_list("animation_json", flat=True).get(pk=stimulus_pk))
    data["id"], data["meta"] = _ID, {}  # the conditions and provenance stay hidden
    return json.dumps(data, separators=(",", ":"))


def anonymised_json(stimulus: Stimulus, index: int) -> bytes:
    """The animation as the virtual Pepper reads it, with id ``animation-{index + 1}`` and no meta."""
    return _encoded(stimulus.pk, stimulus.sha256).replace(json.dumps(_ID), json.dumps(f"animation-{index + 1}"), 1).encode()
