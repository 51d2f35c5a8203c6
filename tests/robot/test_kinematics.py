"""Forward kinematics of the carried chain against the URDF it was copied from."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from robot.kinematics import CHAIN, JS_MODEL_PATH, forward_kinematics, js_model, positions
from robot.pepper import JOINT_NAMES, MAX_VELOCITY, STAND_INIT

URDF = Path(__file__).resolve().parents[3] / "shared" / "reference" / "pepper.urdf"


@pytest.fixture(scope="module")
def urdf() -> dict[str, dict]:
    """Every <joint> of ../shared/reference/pepper.urdf: parent, child, origin, axis, limits."""
    if not URDF.exists():
        pytest.fail(f"the URDF is expected at {URDF} (../shared/reference/pepper.urdf)")
    joints = {}
    for j in ET.parse(URDF).getroot().findall("joint"):  # direct children (not <transmission>)
        origin = j.find("origin")
        axis = j.find("axis")
        limit = j.find("limit")
        joints[j.get("name")] = {
            "type": j.get("type"), "parent": j.find("parent").get("link"), "child": j.find("child").get("link"),
            "xyz": [float(v) for v in origin.get("xyz", "0 0 0").split()] if origin is not None else [0.0] * 3,
            "rpy": [float(v) for v in origin.get("rpy", "0 0 0").split()] if origin is not None else [0.0] * 3,
            "axis": [float(v) for v in axis.get("xyz").split()] if axis is not None else None,
            "velocity": float(limit.get("velocity")) if limit is not None else None,
        }
    return joints


def _urdf_pose(urdf: dict, link: str, q: dict[str, float]) -> np.ndarray:
    """Pose of ``link`` in base_footprint, by walking the URDF's own tree (independent code:
    scipy's rotations, the URDF's numbers)."""
    from scipy.spatial.transform import Rotation

    by_child = {j["child"]: (name, j) for name, j in urdf.items()}

    def in_torso(l: str) -> np.ndarray:
        if l == "torso":
            return np.eye(4)
        name, j = by_child[l]
        t = np.eye(4)
        t[:3, :3] = Rotation.from_euler("xyz", j["rpy"]).as_matrix()  # extrinsic x, y, z = URDF rpy
        t[:3, 3] = j["xyz"]
        if j["type"] == "revolute" and name in q and not name.endswith("Hand"):
            r = np.eye(4)
            r[:3, :3] = Rotation.from_rotvec(np.array(j["axis"]) * q[name]).as_matrix()
            t = t @ r
        return in_torso(j["parent"]) @ t

    return np.linalg.inv(in_torso("base_footprint")) @ in_torso(link)


@pytest.mark.parametrize("link", ["CameraTop_frame", "Head", "l_gripper", "r_gripper", "l_wrist", "r_wrist"])
def test_standinit_head_and_hands_match_the_urdf(urdf, link):
    """At StandInit the head and hands sit where the URDF puts them, within 1 mm."""
    ours = positions(STAND_INIT)[link]
    ref = _urdf_pose(urdf, link, STAND_INIT)[:3, 3]
    assert np.linalg.norm(ours - ref) < 1e-3


def test_random_postures_match_the_urdf(urdf):
    """For random postures, every frame's pose (position and rotation) matches the URDF."""
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = {n: float(rng.uniform(-0.8, 0.8)) for n in JOINT_NAMES}
        ours = forward_kinematics(q)
        for link in ("CameraTop_frame", "l_gripper", "r_gripper", "torso", "Tablet_frame"):
            np.testing.assert_allclose(ours[link], _urdf_pose(urdf, link, q), atol=1e-6)


def test_carried_numbers_are_the_urdf_numbers(urdf):
    """Each joint of the carried chain has the URDF's parent, child, origin and axis, and
    robot.pepper's maximum velocities are the URDF's."""
    for joint in CHAIN:
        ref = urdf[joint.name]
        assert (joint.parent, joint.child) == (ref["parent"], ref["child"])
        np.testing.assert_allclose(joint.xyz, ref["xyz"], atol=1e-9)
        np.testing.assert_allclose(joint.rpy, ref["rpy"], atol=1e-9)
        if joint.axis is not None:
            assert ref["type"] == "revolute"
            np.testing.assert_allclose(joint.axis, ref["axis"])
    assert set(JOINT_NAMES) <= {j.name for j in CHAIN}
    for name in JOINT_NAMES:
        assert MAX_VELOCITY[name] == pytest.approx(urdf[name]["velocity"])


def test_standinit_proportions():
    """Pepper is 1.2 m tall: at StandInit the top camera is at about 1.17 m, hands below the hip."""
    p = positions(STAND_INIT)
    assert 1.1 < p["CameraTop_frame"][2] < 1.2
    assert p["l_gripper"][1] > 0 > p["r_gripper"][1]  # left hand on the robot's left (+y)
    assert p["l_gripper"][2] < p["torso"][2]


def test_js_model_is_generated_from_the_tables():
    """robot/static/robot/pepper_model.js is what `python -m robot.kinematics` writes."""
    assert JS_MODEL_PATH.read_text(encoding="utf-8") == js_model()
