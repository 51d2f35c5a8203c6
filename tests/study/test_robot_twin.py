"""The twin view (study.lab.views): a virtual Pepper mirroring one of the experimenter's own
robots; other experimenters' robots and addresses no own study uses are refused."""
from __future__ import annotations

import pytest
from django.urls import reverse

from robot.pepper import JOINT_NAMES, STAND_INIT
from study.lab import views as lab_views
from tests.study.experimenter_helpers import login_client
from tests.study.factories import create_study

pytestmark = pytest.mark.django_db


@pytest.fixture(autouse=True)
def no_kept_twins():
    """Each test connects afresh: a port freed by one test's simulated Pepper may be reused."""
    yield
    lab_views._twins.clear()


def test_twin_state_of_the_virtual_robot(tmp_path, settings):
    """The twin state of the virtual robot is its posture (StandInit when idle)."""
    settings.VAR_DIR = tmp_path
    client = login_client("exp")
    state = client.get(reverse("lab_robot:twin_state"), {"robot": "virtual"}).json()
    assert state["connected"] is True
    assert state["posture"]["HeadPitch"] == pytest.approx(STAND_INIT["HeadPitch"])
    assert client.get(reverse("lab_robot:twin"), {"robot": "virtual"}).status_code == 200


def test_twin_state_of_a_fake_lab_robot(fake_pepper):
    """One's own study's NAOqi robot is mirrored: the twin state carries the fake Pepper's posture
    and LEDs; addresses none of one's studies uses are refused."""
    create_study("lab", owner_name="exp", robot_address=fake_pepper.endpoint)
    client = login_client("exp")
    fake_pepper.joints[JOINT_NAMES.index("HeadYaw")] = 0.4
    fake_pepper.leds[0] = 1.0
    state = client.get(reverse("lab_robot:twin_state"), {"robot": fake_pepper.endpoint}).json()
    assert state["connected"] is True and state["robot"] == fake_pepper.endpoint
    assert state["posture"]["HeadYaw"] == pytest.approx(0.4)
    assert state["leds"][0] == 1.0
    assert client.get(reverse("lab_robot:twin_state"), {"robot": "tcp://10.0.0.1:9559"}).status_code == 404


def test_twin_lists_and_polls_only_ones_own_robots(fake_pepper):
    """Bob's twin page lists the virtual robot and his own robot, never Alice's; her robot's
    state is a 404 for him (as for an address nobody uses), and he can watch his own."""
    create_study("alice-lab", owner_name="alice", robot_address=fake_pepper.endpoint)
    create_study("bob-lab", owner_name="bob", robot_address="tcp://192.168.77.5:9559")
    bob = login_client("bob")
    page = bob.get(reverse("lab_robot:twin")).content.decode()
    assert "tcp://192.168.77.5:9559" in page and fake_pepper.endpoint not in page
    assert bob.get(reverse("lab_robot:twin"), {"robot": fake_pepper.endpoint}).status_code == 404
    assert bob.get(reverse("lab_robot:twin_state"), {"robot": fake_pepper.endpoint}).status_code == 404
    assert not fake_pepper.calls_to("ALMotion.getAngles")  # nothing was dialled for Bob
    alice = login_client("alice")
    assert alice.get(reverse("lab_robot:twin_state"), {"robot": fake_pepper.endpoint}).json()["connected"]


def test_twin_refuses_a_stored_address_outside_the_allowed_networks(fake_pepper, settings):
    """An address stored before ROBOT_ALLOWED_NETWORKS was narrowed is listed but never dialled:
    its state says it is outside the allowed networks, and the robot received no call."""
    create_study("lab", owner_name="exp", robot_address=fake_pepper.endpoint)
    settings.ROBOT_ALLOWED_NETWORKS = ["192.168.0.0/16"]
    state = login_client("exp").get(reverse("lab_robot:twin_state"), {"robot": fake_pepper.endpoint}).json()
    assert state["connected"] is False and "ROBOT_ALLOWED_NETWORKS" in state["detail"]
    assert fake_pepper.calls == []


def test_robot_layer_views_import_nothing_of_the_study_app():
    """robot/views.py and robot/urls.py import nothing from study/ (issue 14): the pages that need
    studies are in study.lab.views."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    for name in ("robot/views.py", "robot/urls.py"):
        tree = ast.parse((root / name).read_text())
        imported = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module]
        imported += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        assert not [m for m in imported if m == "study" or m.startswith("study.")], name
