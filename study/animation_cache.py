"""The anonymised animation JSON the participant's page fetches, encoded once per process.

Encoding an animation's ~30,000 floats as JSON costs tens of milliseconds, and every participant
fetches every animation of every trial: under load that was most of the server's time
(bench/load_study.py). Stimuli never change once a participant has been shown them
(``study.stimuli`` refuses to), so the anonymised body is encoded once per server into Django's
cache (shared by the workers: files in production), each worker keeps the bodies it served in
memory (``MAX_CACHED`` of them, ~0.1-0.4 MB each), and only the per-position id is put in.
"""
from __future__ import annotations

import json
from functools import lru_cache

from django.core.cache import cache

from study.models import Stimulus

MAX_CACHED = 256  # all 252 stimuli of the paper's library fit
_ID = "\u0000animation-id\u0000"  # a placeholder that cannot occur in the encoded frames


@lru_cache(maxsize=MAX_CACHED)
def _encoded(stimulus_pk: int, sha256: str) -> str:
    # Keyed by the frames' hash too: a stimulus re-imported with other frames is encoded afresh.
    key = f"study:animation-json:{stimulus_pk}:{sha256}"
    body = cache.get(key)
    if body is None:
        data = json.loads(Stimulus.objects.values_list("animation_json", flat=True).get(pk=stimulus_pk))
        data["id"], data["meta"] = _ID, {}  # the conditions and provenance stay hidden
        body = json.dumps(data, separators=(",", ":"))
        cache.set(key, body, timeout=None)
    return body


def anonymised_json(stimulus: Stimulus, index: int) -> bytes:
    """The animation as the virtual Pepper reads it, with id ``animation-{index + 1}`` and no meta."""
    return _encoded(stimulus.pk, stimulus.sha256).replace(json.dumps(_ID), json.dumps(f"animation-{index + 1}"), 1).encode()
