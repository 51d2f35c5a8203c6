"""The robot pages: viewer (login, filters, animation JSON) and the play command (the twin view,
which needs studies, is tested in tests/study/test_robot_twin.py)."""
from __future__ import annotations

import json

import pytest
from django.core.management import CommandError, call_command
from django.urls import reverse

from robot.pepper import JOINT_NAMES

from .conftest import wave_animation

pytestmark = pytest.mark.django_db


@pytest.fixture
def experimenter(client, django_user_model):
    user = django_user_model.objects.create_user("exp")  # no password: nothing to hash
    client.force_login(user)
    return user


@pytest.fixture
def stimuli():
    from study.models import Stimulus
    from tests.study.factories import test_library

    library = test_library()
    rows = [
        Stimulus.from_animation(wave_animation(30, id="Happy_4"), "designed", source="Happy_4"),
        Stimulus.from_animation(wave_animation(40, id="gen_negative_low_LD1_0"), "generated", library=library,
                                v_cond="negative", a_cond="low", axis="LD1", radius=3, longitude=0, c=0.0),
        Stimulus.from_animation(wave_animation(50, id="gen_positive_high_LD3_5"), "generated", library=library,
                                v_cond="positive", a_cond="high", axis="LD3", radius=5, longitude=5, c=1.0),
    ]
    for r in rows:
        r.save()
    return rows


def test_viewer_requires_login(client):
    """Anonymous visitors are sent to the login page."""
    response = client.get(reverse("robot:viewer"))
    assert response.status_code == 302 and "login" in response["Location"]


def test_viewer_lists_and_filters_animations(client, experimenter, stimuli):
    """The viewer lists designed and generated stimuli and filters by v_cond, a_cond and axis."""
    page = client.get(reverse("robot:viewer")).content.decode()
    assert all(s.animation in page for s in stimuli)
    assert 'id="pepper-A"' in page and 'id="pepper-B"' in page  # two side by side
    filtered = client.get(reverse("robot:viewer"), {"v_cond": "negative", "axis": "LD1"}).content.decode()
    assert "gen_negative_low_LD1_0" in filtered
    assert "gen_positive_high_LD3_5" not in filtered and "Happy_4</td>" not in filtered
    none = client.get(reverse("robot:viewer"), {"a_cond": "high", "axis": "LD1"}).content.decode()
    assert "No animation matches" in none


def test_animation_json_is_the_generator_format(client, experimenter, stimuli):
    """An animation's JSON is what VirtualPepper.load reads; unknown ids are 404."""
    data = client.get(reverse("robot:animation_json", args=["gen_negative_low_LD1_0"])).json()
    assert data["format"] == "pepper-animation/1" and len(data["frames"]) == 40
    assert data["joint_names"] == list(JOINT_NAMES)
    assert client.get(reverse("robot:animation_json", args=["nope"])).status_code == 404
    client.logout()
    assert client.get(reverse("robot:animation_json", args=["Happy_4"])).status_code == 302


def test_play_command_plays_a_file_on_the_fake_pepper(fake_pepper, tmp_path, capsys):
    """`play FILE --robot tcp://...` prepares the robot, plays, prints the report, and leaves
    the robot resting with its autonomous life as it found it."""
    path = tmp_path / "wave.json"
    path.write_text(wave_animation(60).to_json())
    call_command("play", str(path), robot=fake_pepper.endpoint)
    out = capsys.readouterr().out
    assert "wave on tcp://" in out and "completed" in out and "calls sent: 20" in out
    assert [c["args"] for c in fake_pepper.calls_to("ALAutonomousLife.setState")] == [("disabled",), ("solitary",)]
    assert len(fake_pepper.calls_to("ALMotion.rest")) == 1
    assert fake_pepper.life_state == "solitary" and not fake_pepper.awake


def test_play_command_uses_the_study_robot_and_stimulus_ids(fake_pepper, stimuli, django_user_model, capsys):
    """Without --robot the study's robot plays; a stimulus id names the animation."""
    from study.models import Study

    owner = django_user_model.objects.create_user("owner")
    Study.objects.create(name="lab", owner=owner, robot_address=fake_pepper.endpoint)
    call_command("play", "gen_positive_high_LD3_5")
    assert "gen_positive_high_LD3_5 on " + fake_pepper.endpoint in capsys.readouterr().out
    assert len(fake_pepper.calls_to("ALMotion.angleInterpolation")[0]["args"][1][0]) == 50


def test_play_command_errors_name_what_is_wrong(tmp_path):
    """A missing stimulus, a bad file or an unreachable robot is a CommandError saying so."""
    with pytest.raises(CommandError, match="no stimulus, designed animation or .json/.csv file named 'Nope_1'"):
        call_command("play", "Nope_1", robot="virtual")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"id": "x"}))
    with pytest.raises(CommandError, match="missing key 'fps'"):
        call_command("play", str(bad), robot="virtual")
    good = tmp_path / "good.json"
    good.write_text(wave_animation(10).to_json())
    with pytest.raises(CommandError, match="cannot connect"):
        call_command("play", str(good), robot="tcp://127.0.0.1:1")
    with pytest.raises(CommandError, match="robot address must be"):
        call_command("play", str(good), robot="pepper.local")


def test_virtual_robot_plays_on_its_clock(tmp_path):
    """The virtual robot keeps the timeline: status() mid-play shows the animation's posture,
    and the report covers the timeline's duration."""
    import threading
    import time

    from robot.virtual import VirtualRobot

    robot = VirtualRobot(tmp_path / "state.json")
    robot.prepare()
    anim = wave_animation(25)  # 1 s at 25 fps, after a 0.5 s ramp
    result = {}
    thread = threading.Thread(target=lambda: result.update(report=robot.play(anim)))
    thread.start()
    time.sleep(0.9)
    status = robot.status()
    assert status.playing and len(status.leds) == 48
    thread.join()
    report = result["report"]
    assert report.completed and report.calls == 0
    assert report.duration == pytest.approx(report.nominal, abs=0.2)
    assert not robot.status().playing


def test_fake_pepper_command_serves_naoqi(tmp_path):
    """`manage.py fake_pepper --listen ... --speed ...` serves a robot that NaoqiRobot plays on."""
    import socket
    import subprocess
    import sys
    from pathlib import Path

    from robot.naoqi import NaoqiRobot

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen([sys.executable, "manage.py", "fake_pepper", "--listen", f"tcp://127.0.0.1:{port}",
                             "--speed", "50"], cwd=root, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        lines = []
        while not any("fake Pepper listening" in l for l in lines) and len(lines) < 20:
            lines.append(proc.stdout.readline())  # libqi logs to stdout too
        assert f"fake Pepper listening on tcp://127.0.0.1:{port}" in lines[-1]
        robot = NaoqiRobot(f"tcp://127.0.0.1:{port}", connect_timeout=5.0)
        robot.prepare()
        report = robot.play(wave_animation(100))
        robot.close()
        assert report.completed, report.reason
    finally:
        proc.terminate()
        proc.wait(timeout=10)
