"""What identifies a generated library, without torch: the checkpoint's SHA-256 and the sampling
settings (the time base ``steps``, how the decoder runs, which designed set the version shows).

``library_key`` is the one key: ``generator.library`` labels its rows with the settings, and the
study keys its ``LibraryVersion`` rows by it. Its form is the one migration 0004 stored,
``{checkpoint}/{canonical JSON of the sampling, defaults filled in}``, e.g.
``3f2a…/{"decode":"float64","designed":"repaired","steps":"radius"}``; the keys migration 0004
stored (``3f2a…/{"steps":"radius"}``) migration 0008 rewrote with the settings those versions had.
"""
from __future__ import annotations

import json

from generator.torus import SamplingError

STEPS = ("radius", "constant")  # the time-base variants of the library
CONSTANT_STEPS = 20             # steps per segment of every radius in the "constant" variant (the medium radius's)
# The paper's steps (15/20/25 interpolation steps for radius 3/4/5); the decoder run in float64 and
# rounded to float32, so the frames are the same on every CPU (generator.decode.decode_points);
# the designed animations shown with their recording glitches repaired (generator.repair: the
# study's shared designed set with glitch_repair true). Versions imported before these two settings
# existed have "decode": "float32" and "designed": "recorded" (study migration 0008): their
# studies keep the frames they showed.
DEFAULT_SAMPLING = {"steps": "radius", "decode": "float64", "designed": "repaired"}


def check_steps(steps: str) -> str:
    """``steps`` if it names a variant, else a SamplingError listing them."""
    if steps not in STEPS:
        raise SamplingError(f"steps must be one of {', '.join(STEPS)} (radius: the paper's 15/20/25 steps per "
                            f"segment; constant: {CONSTANT_STEPS} at every radius), got {steps!r}")
    return steps


def sampling(steps: str = "radius") -> dict:
    """The sampling settings of a library built now with the ``steps`` variant (SamplingError for
    an unknown one)."""
    return full_sampling({"steps": check_steps(steps)})


def full_sampling(settings: dict | None = None) -> dict:
    """The sampling settings with the defaults filled in, so {} and {"steps": "radius"} are one key."""
    return {**DEFAULT_SAMPLING, **(settings or {})}


def library_key(checkpoint_sha256: str, settings: dict | None = None) -> str:
    """The key of the library decoded by the checkpoint with SHA-256 ``checkpoint_sha256`` with the
    sampling ``settings`` (defaults filled in)."""
    return f"{checkpoint_sha256}/{json.dumps(full_sampling(settings), sort_keys=True, separators=(',', ':'))}"
