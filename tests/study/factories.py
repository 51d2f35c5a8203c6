"""Small synthetic stimuli, studies and participants for the study tests.

The real stimuli come from the dataset and the generator's library; these are a few frames each
(so tests and browser runs are fast) with the same provenance columns.
"""
from __future__ import annotations

import numpy as np
from django.contrib.auth import get_user_model

from generator.library_key import library_key
from robot.animation import Animation
from robot.pepper import JOINT_NAMES, LED_COLUMNS, STAND_INIT
from study import protocol
from study.models import LibraryVersion, ServedAnimation, Stimulus, Study
from study.stimuli import served

AXES = ("LD1", "LD2", "LD3")
LONGITUDES = range(8)


def make_animation(animation_id: str, n_frames: int = 5, fps: float = 25.0, seed: int = 0) -> Animation:
    """StandInit with a small arm wave and coloured eyes: (n_frames, 17) rad, (n_frames, 48) in [0, 1]."""
    rng = np.random.default_rng(seed)
    stand = np.array([STAND_INIT[name] for name in JOINT_NAMES])
    t = np.linspace(0.0, np.pi, n_frames)[:, None]
    wave = 0.3 * np.sin(t) * rng.uniform(-1, 1, size=(1, len(JOINT_NAMES)))
    leds = np.clip(0.5 + 0.5 * np.sin(t + rng.uniform(0, np.pi, size=(1, len(LED_COLUMNS)))), 0, 1)
    return Animation(animation_id, stand + wave, leds, fps)


TEST_CHECKPOINT = "0" * 64


def test_library(checkpoint: str = TEST_CHECKPOINT, steps: str = "radius") -> LibraryVersion:
    """The library version of a (pretend) checkpoint, made on first use."""
    version = LibraryVersion.objects.filter(key=library_key(checkpoint, {"steps": steps})).first()
    return version or LibraryVersion.objects.create(checkpoint=checkpoint, sampling={"steps": steps})


def create_stimuli(n_frames: int = 5, fps: float = 25.0, n_designed: int = 36, longitudes=LONGITUDES,
                   library: LibraryVersion | None = None, seed: int = 1000) -> list[Stimulus]:
    """``n_designed`` designed stimuli and the generated library's layout (3 axes x ``longitudes`` per
    v_cond x a_cond cell: 216 with the default) in ``library`` (default: ``test_library()``), each
    ``n_frames`` long; ``seed`` varies the generated frames."""
    rows = []
    longitudes = list(longitudes)
    if longitudes and library is None:
        library = test_library()
    for i in range(n_designed):
        anim = make_animation(f"Designed_{i}", n_frames, fps, seed=i)
        rows.append(Stimulus.from_animation(anim, "designed", source=anim.id))
    k = seed
    for v_cond, c in protocol.V_CONDS.items():
        for a_cond, radius in protocol.A_CONDS.items():
            for axis in AXES:
                for longitude in longitudes:
                    k += 1
                    anim = make_animation(f"gen_{v_cond}_{a_cond}_{axis}_{longitude}", n_frames, fps, seed=k)
                    rows.append(Stimulus.from_animation(
                        anim, "generated", v_cond=v_cond, a_cond=a_cond, c=c, radius=radius, axis=axis,
                        longitude=longitude, checkpoint=library.checkpoint, library=library))
    created = Stimulus.objects.bulk_create(rows)
    # The page's encoding of each, as the importer stores it (study.stimuli.served.store): so a
    # page load in a test reads it, as in a real study, instead of writing it on first use.
    ServedAnimation.objects.bulk_create([ServedAnimation(stimulus=s, sha256=s.sha256, body=served.encode(s.animation_json))
                                         for s in created])
    return created


def create_study(name: str = "test-study", owner_name: str = "experimenter", **fields) -> Study:
    """A study owned by a (new or existing) user ``owner_name``."""
    owner, _ = get_user_model().objects.get_or_create(username=owner_name)
    return Study.objects.create(name=name, owner=owner, seed=fields.pop("seed", 1234), **fields)


def second_owner_study(study: Study) -> Study:
    """Another experimenter's study of the same name (names are unique per experimenter only)."""
    owner = get_user_model().objects.create_user("second-owner", password="x")
    return Study.objects.create(name=study.name, owner=owner, seed=study.seed, robot_address="virtual",
                                counts=study.counts, library=study.library)
