"""Choregraphe .xar export: keyframe reduction within the stated error, and the re-interpolating reader."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from generator.designed import designed_animations
from generator.xar import HANDS, MAX_ERROR_DEG, MAX_ERROR_HAND, read_xar, reduce_keyframes, to_xar
from robot.animation import Animation, AnimationError
from robot.pepper import JOINT_NAMES, STAND_INIT

NS = "{http://www.aldebaran-robotics.com/schema/choregraphe/project.xsd}"
HAND_COLUMNS = [JOINT_NAMES.index(h) for h in HANDS]
ANGLE_COLUMNS = [j for j in range(len(JOINT_NAMES)) if j not in HAND_COLUMNS]


def smooth_animation(n: int = 300, seed: int = 0) -> Animation:
    """Sums of random sines around StandInit: a motion like the generated ones."""
    rng = np.random.default_rng(seed)
    t = np.arange(n)[:, None] / 25.0
    base = np.array([STAND_INIT[j] for j in JOINT_NAMES])
    joints = base + 0.2 * np.sin(2 * np.pi * rng.uniform(0.1, 0.6, 17) * t + rng.uniform(0, 6, 17))
    joints[:, HAND_COLUMNS] = np.clip(joints[:, HAND_COLUMNS], 0.02, 0.98)
    return Animation("smooth", joints, rng.uniform(0, 1, (n, 48)))


def test_reduction_keeps_only_what_linear_interpolation_needs():
    """A straight ramp needs 2 keys; a sine keeps the ends and stays within the tolerance at every frame."""
    assert list(reduce_keyframes(np.linspace(0, 10, 50), 0.1)) == [0, 49]
    values = 30 * np.sin(np.linspace(0, 6, 400))
    keys = reduce_keyframes(values, 0.5)
    assert keys[0] == 0 and keys[-1] == 399 and len(keys) < 60
    assert np.abs(np.interp(np.arange(400), keys, values[keys]) - values).max() <= 0.5


def test_xar_keyframes_reinterpolate_within_the_stated_error(tmp_path):
    """Read back, every joint at every frame is within 0.5 degrees (hands within 0.005) of the original,
    with far fewer keys than frames."""
    animation = smooth_animation()
    path = tmp_path / "behavior.xar"
    path.write_text(to_xar(animation))
    back = read_xar(path)
    assert back.n_frames == animation.n_frames and back.fps == 25
    error = np.abs(back.joints - animation.joints)
    assert np.degrees(error[:, ANGLE_COLUMNS]).max() <= MAX_ERROR_DEG + 1e-6
    assert error[:, HAND_COLUMNS].max() <= MAX_ERROR_HAND + 1e-6
    n_keys = path.read_text().count("<Key ")
    assert n_keys < 0.5 * 17 * animation.n_frames


def test_a_tighter_tolerance_keeps_more_keys(tmp_path):
    """The stated error is a real parameter: 0.1 degrees keeps more keys and meets 0.1 degrees."""
    animation = smooth_animation(seed=3)
    loose, tight = to_xar(animation), to_xar(animation, max_error_deg=0.1)
    assert tight.count("<Key ") > loose.count("<Key ")
    (tmp_path / "t.xar").write_text(tight)
    error = np.abs(read_xar(tmp_path / "t.xar").joints - animation.joints)
    assert np.degrees(error[:, ANGLE_COLUMNS]).max() <= 0.1 + 1e-6


def test_xar_has_the_choregraphe_layout():
    """One timeline at 25 fps sized to the animation, 17 actuator curves in degrees (hands unit 1),
    1-based frame numbers, linear tangents."""
    animation = smooth_animation(n=120)
    root = ET.fromstring(to_xar(animation))
    assert root.tag == f"{NS}ChoregrapheProject" and root.get("xar_version") == "3"
    timeline = next(t for t in root.iter(f"{NS}Timeline") if t.get("enable") == "1")
    assert timeline.get("fps") == "25" and timeline.get("size") == "120"
    curves = list(timeline.iter(f"{NS}ActuatorCurve"))
    assert [c.get("actuator") for c in curves] == list(JOINT_NAMES)
    assert {c.get("actuator") for c in curves if c.get("unit") == "1"} == set(HANDS)
    frames = [int(k.get("frame")) for k in curves[0].iter(f"{NS}Key")]
    assert frames[0] == 1 and frames[-1] == 120
    assert {t.get("interpType") for t in curves[0].iter(f"{NS}Tangent")} == {"linear"}


def test_xar_of_a_designed_animation(rebl_dir, tmp_path):
    """A recorded animation exports within the stated error too."""
    animation = designed_animations(rebl_dir)[0]
    (tmp_path / "d.xar").write_text(to_xar(animation))
    error = np.abs(read_xar(tmp_path / "d.xar").joints - animation.joints)
    assert np.degrees(error[:, ANGLE_COLUMNS]).max() <= MAX_ERROR_DEG + 1e-6


def test_reader_reads_the_datasets_own_choregraphe_files(rebl_dir):
    """The reader takes the animators' behavior.xar: Happy_4 is 60 frames at 25 fps, HeadPitch keyed at
    -19.4 degrees on frame 16, joints without a curve at StandInit."""
    path = rebl_dir / "executable_animations" / "plymouth-animations" / "Positive" / "Calm" / "Happy_4" / "behavior.xar"
    animation = read_xar(path)
    assert animation.id == "Happy_4" and animation.n_frames == 60 and animation.fps == 25
    assert animation.joints[15, JOINT_NAMES.index("HeadPitch")] == pytest.approx(np.radians(-19.4))
    assert animation.joints[0, JOINT_NAMES.index("HeadPitch")] == pytest.approx(np.radians(-19.4))  # held before


def test_reader_rejects_files_that_are_not_timelines(tmp_path):
    """Non-XML, or XML without actuator curves, is an AnimationError naming the file."""
    bad = tmp_path / "bad.xar"
    bad.write_text("not xml at all")
    with pytest.raises(AnimationError, match="bad.xar: not a readable .xar XML file"):
        read_xar(bad)
    empty = tmp_path / "empty.xar"
    empty.write_text('<ChoregrapheProject xmlns="http://www.aldebaran-robotics.com/schema/choregraphe/project.xsd"/>')
    with pytest.raises(AnimationError, match="empty.xar: no timeline with actuator curves"):
        read_xar(empty)
