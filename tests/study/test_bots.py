"""Bot participants take the real pages over HTTP and check them on the way."""
from __future__ import annotations

import random

import pytest
from django.core.management import call_command

from study.bots import Answers, BotError, run_bot
from study.models import GodspeedAnswer, Participant, Trial
from study.participant.plan import create_participants

pytestmark = pytest.mark.django_db(transaction=True)


def test_a_bot_completes_the_study_over_http(live_server, study):
    """run_bot goes from the link to the completion code through every page; all its answers are
    stored and each request's latency is reported."""
    participant = create_participants(study, 1)[0]
    result = run_bot(live_server.url, participant.code, seed=3)
    participant.refresh_from_db()
    assert result.completed and result.completion_code == participant.completion_code
    assert participant.status == "completed"
    assert Trial.objects.filter(participant=participant, answered_at__isnull=False).count() == 4 + 10
    assert GodspeedAnswer.objects.filter(trial__participant=participant).count() == 44
    steps = len(participant.plan["steps"])
    assert result.pages == steps + 1  # the welcome page and every step
    assert all(t > 0 for _, t in result.latencies)


def test_run_bots_command_plays_n_participants(live_server, study, capsys):
    """run_bots --participants 2 creates two links and completes both, with answers on the grid."""
    call_command("run_bots", study=study.name, participants=2, seed=1, base_url=live_server.url)
    assert "2 of 2 bot participants completed" in capsys.readouterr().out
    assert Participant.objects.filter(study=study, status="completed").count() == 2
    for t in Trial.objects.filter(part="B"):
        assert round(t.valence * 100) == pytest.approx(t.valence * 100) and 1 <= t.attention <= 5


class LateAnswers(Answers):
    """Answers a Likert item with a value outside 1-5."""

    def likert(self, trial):
        return {"attention": 9, "emotion": 3}


def test_a_bot_reports_a_refused_answer(live_server, study):
    """When the server refuses a submission, the bot stops with an error naming the step."""
    participant = create_participants(study, 1)[0]
    with pytest.raises(BotError, match="likert submit answered 400"):
        run_bot(live_server.url, participant.code, answers=LateAnswers(random.Random(0)))
