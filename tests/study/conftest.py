"""Fixtures of the study tests: tiny stimuli, a study with small counts, participants."""
from __future__ import annotations

import socketserver

import pytest

from study.participant.plan import create_participants, start_participant
from tests.study.factories import create_stimuli, create_study

# The test live server (socketserver) leaves Nagle's algorithm on: with the client's delayed ACK
# every response then waits ~40 ms. Production servers (gunicorn) set TCP_NODELAY; so do we.
socketserver.StreamRequestHandler.disable_nagle_algorithm = True

# Small counts keep a whole participant run to a few dozen requests.
SMALL = {"godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1}


@pytest.fixture
def stimuli(db):
    """6 designed and 27 generated (one per axis and cell) stimuli of 3 frames: enough for SMALL."""
    return create_stimuli(n_frames=3, n_designed=6, longitudes=range(1))


@pytest.fixture
def study(stimuli):
    return create_study(counts=SMALL)


@pytest.fixture
def participant(study):
    """A participant who has pressed Start."""
    return start_participant(create_participants(study, 1)[0])
