"""Pepper's kinematic chain and its forward kinematics.

Joint origins (xyz in metres, rpy in radians) and axes are copied as numbers from the public
``pepper_description`` URDF (ros-naoqi/pepper_robot, Apache-2.0,
``pepper1.0_generated_urdf/pepper.urdf``; robot name ``JulietteY20MP``). The URDF itself is not
part of the project. Frames follow the URDF: x forward, y to the robot's left, z up.

The URDF's root is ``torso``; the legs hang from it (HipRoll, HipPitch, KneePitch, then the fixed
``base_footprint`` on the floor). Pepper stands on its wheels, so :func:`forward_kinematics` gives
every frame in the floor frame ``base_footprint``: the torso pose follows from inverting the leg
chain. The virtual Pepper in the browser builds the same chain from ``pepper_model.js``, which
:func:`write_js_model` generates from the tables below (run ``python -m robot.kinematics``).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from robot.pepper import FPS, JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS, NEUTRAL_EYES, NEUTRAL_FADE_S, STAND_INIT


@dataclass(frozen=True)
class Joint:
    """One URDF joint: ``child`` sits at ``xyz``/``rpy`` in ``parent``, turning about ``axis``."""

    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] | None = None  # None: a fixed joint


# Source: pepper.urdf, the <joint> elements of the same names (origin, axis, parent, child).
CHAIN: tuple[Joint, ...] = (
    # torso -> head
    Joint("HeadYaw", "torso", "Neck", (-0.038, 0.0, 0.1699), axis=(0.0, 0.0, 1.0)),
    Joint("HeadPitch", "Neck", "Head", (0.0, 0.0, 0.0), axis=(0.0, 1.0, 0.0)),
    # torso -> legs -> floor
    Joint("HipRoll", "torso", "Hip", (2e-05, 0.0, -0.139), axis=(1.0, 0.0, 0.0)),
    Joint("HipPitch", "Hip", "Pelvis", (0.0, 0.0, -0.079), axis=(0.0, 1.0, 0.0)),
    Joint("KneePitch", "Pelvis", "Tibia", (0.0, 0.0, -0.268), axis=(0.0, 1.0, 0.0)),
    Joint("base_footprint_joint", "Tibia", "base_footprint", (0.0, 0.0, -0.334)),
    # left arm
    Joint("LShoulderPitch", "torso", "LShoulder", (-0.057, 0.14974, 0.08682), axis=(0.0, 1.0, 0.0)),
    Joint("LShoulderRoll", "LShoulder", "LBicep", (0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0)),
    Joint("LElbowYaw", "LBicep", "LElbow", (0.1812, 0.015, 0.00013), (0.0, -0.157079, 0.0), (1.0, 0.0, 0.0)),
    Joint("LElbowRoll", "LElbow", "LForeArm", (0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0)),
    Joint("LWristYaw", "LForeArm", "l_wrist", (0.15, 0.0, 0.0), axis=(1.0, 0.0, 0.0)),
    Joint("LHand", "l_wrist", "l_gripper", (0.025, 0.0, 0.0), axis=(1.0, 0.0, 0.0)),
    # right arm
    Joint("RShoulderPitch", "torso", "RShoulder", (-0.057, -0.14974, 0.08682), axis=(0.0, 1.0, 0.0)),
    Joint("RShoulderRoll", "RShoulder", "RBicep", (0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0)),
    Joint("RElbowYaw", "RBicep", "RElbow", (0.1812, -0.015, 0.00013), (0.0, -0.157079, 0.0), (1.0, 0.0, 0.0)),
    Joint("RElbowRoll", "RElbow", "RForeArm", (0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0)),
    Joint("RWristYaw", "RForeArm", "r_wrist", (0.15, 0.0, 0.0), axis=(1.0, 0.0, 0.0)),
    Joint("RHand", "r_wrist", "r_gripper", (0.025, 0.0, 0.0), axis=(1.0, 0.0, 0.0)),
    # fixed frames the virtual Pepper places shapes on
    Joint("CameraTop_sensor_fixedjoint", "Head", "CameraTop_frame", (0.08601, 0.0, 0.16284)),
    Joint("CameraBottom_sensor_fixedjoint", "Head", "CameraBottom_frame", (0.09262, 0.0, 0.06177), (0.0, 0.698132, 0.0)),
    Joint("Tablet_sensor_fixedjoint", "torso", "Tablet_frame", (0.0839249, 0.0, 0.06251), (0.0, -0.523599, 0.0)),
    Joint("WheelFL", "Tibia", "WheelFL_link", (0.09, 0.155, -0.264), (0.0, 0.0, 1.07517)),
    Joint("WheelFR", "Tibia", "WheelFR_link", (0.09, -0.155, -0.264), (0.0, 0.0, -1.07517)),
    Joint("WheelB", "Tibia", "WheelB_link", (-0.17, 0.0, -0.264), (0.0, 0.0, -3.14159)),
)

ROOT = "torso"          # the URDF's root link
FLOOR = "base_footprint"  # the frame forward_kinematics reports in


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF rotation: fixed-axis roll about x, then pitch about y, then yaw about z (3x3)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def axis_angle_matrix(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    """Rodrigues' rotation about a unit ``axis`` by ``angle`` radians (3x3)."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def joint_transform(joint: Joint, angle: float = 0.0) -> np.ndarray:
    """4x4 pose of ``joint.child`` in ``joint.parent`` at ``angle`` (ignored for fixed joints)."""
    t = np.eye(4)
    t[:3, :3] = rpy_matrix(*joint.rpy)
    t[:3, 3] = joint.xyz
    if joint.axis is not None and not joint.name.endswith("Hand"):  # LHand/RHand: an opening, not an angle
        r = np.eye(4)
        r[:3, :3] = axis_angle_matrix(joint.axis, angle)
        t = t @ r
    return t


def forward_kinematics(angles: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
    """4x4 pose of every link of :data:`CHAIN` in the floor frame, for joint ``angles`` (radians;
    joints not given take their StandInit value). The hands' opening does not move a frame."""
    q = dict(STAND_INIT)
    q.update(angles or {})
    in_torso: dict[str, np.ndarray] = {ROOT: np.eye(4)}
    for joint in CHAIN:  # parents come before children in CHAIN
        in_torso[joint.child] = in_torso[joint.parent] @ joint_transform(joint, q.get(joint.name, 0.0))
    floor_from_torso = np.linalg.inv(in_torso[FLOOR])
    return {link: floor_from_torso @ pose for link, pose in in_torso.items()}


def positions(angles: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
    """Position (metres, floor frame) of every link for joint ``angles``."""
    return {link: pose[:3, 3] for link, pose in forward_kinematics(angles).items()}


def js_model() -> str:
    """The ES module ``robot/static/robot/pepper_model.js``: the chain and the robot constants
    the virtual Pepper needs, generated from this module and :mod:`robot.pepper`."""
    data = {
        "FPS": FPS,
        "JOINT_NAMES": list(JOINT_NAMES),
        "JOINT_LIMITS": {k: list(v) for k, v in JOINT_LIMITS.items()},
        "STAND_INIT": STAND_INIT,
        "LED_COLUMNS": list(LED_COLUMNS),
        "NEUTRAL_EYES": list(NEUTRAL_EYES),
        "NEUTRAL_FADE_S": NEUTRAL_FADE_S,
        "CHAIN": [
            {"name": j.name, "parent": j.parent, "child": j.child, "xyz": list(j.xyz),
             "rpy": list(j.rpy), "axis": list(j.axis) if j.axis else None}
            for j in CHAIN
        ],
    }
    lines = ["// Generated by `python -m robot.kinematics` from robot/kinematics.py and robot/pepper.py.",
             "// Joint origins and axes: pepper_description URDF (ros-naoqi/pepper_robot, Apache-2.0).",
             "// Do not edit by hand."]
    for key, value in data.items():
        lines.append(f"export const {key} = {json.dumps(value)};")
    return "\n".join(lines) + "\n"


JS_MODEL_PATH = Path(__file__).resolve().parent / "static" / "robot" / "pepper_model.js"


def write_js_model(path: Path = JS_MODEL_PATH) -> Path:
    """Write :func:`js_model` to ``path``."""
    path.write_text(js_model(), encoding="utf-8")
    return path


if __name__ == "__main__":
    print(write_js_model())
