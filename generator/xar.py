"""Choregraphe timeline export (``behavior.xar``) and a reader that re-interpolates it.

An animator opens the file in Choregraphe (File > Open, or as the ``behavior.xar`` of a behaviour
folder) and edits the motion as a timeline of keyframes. The layout follows the Choregraphe 2.5
projects of the REBL-Pepper dataset (``executable_animations``): a root box holding one timeline
box, ``<Timeline fps="25" size=N>`` and one ``<ActuatorCurve>`` per joint, keys at 1-based frame
numbers, angles in degrees (``unit="0"``), hands as opening fractions (``unit="1"``).

Every frame of an animation would be a key: we keep only the keys needed for the linear
interpolation between them to stay within ``max_error_deg`` of every frame (``max_error_hand``
for the hands), and mark each key's tangents linear (``<Tangent interpType="linear" .../>``, as the
dataset's animators' own files do) so that Choregraphe plays what we checked.
The eye LEDs are not part of a Choregraphe timeline and are not exported here.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from robot.animation import Animation, AnimationError
from robot.pepper import FPS, JOINT_NAMES, LED_COLUMNS, STAND_INIT

MAX_ERROR_DEG = 0.5     # stated export tolerance for angles, degrees
MAX_ERROR_HAND = 0.005  # ... for LHand/RHand, opening fraction
HANDS = ("LHand", "RHand")
_NS = "http://www.aldebaran-robotics.com/schema/choregraphe/project.xsd"


def reduce_keyframes(values: np.ndarray, max_error: float) -> np.ndarray:
    """Indices of the frames to keep so that linear interpolation through them stays within
    ``max_error`` of every value (first and last frame always kept).

    Written by hand: Ramer-Douglas-Peucker with the vertical (value) error instead of the
    perpendicular distance, since the tolerance is on the angle at each frame; no SciPy routine
    does this. Iterative, so that long animations do not hit the recursion limit.
    """
    values = np.asarray(values, dtype=np.float64)
    n = len(values)
    if n <= 2:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    stack = [(0, n - 1)]
    frames = np.arange(n, dtype=np.float64)
    while stack:
        lo, hi = stack.pop()
        if hi - lo < 2:
            continue
        inner = slice(lo + 1, hi)
        line = values[lo] + (values[hi] - values[lo]) * (frames[inner] - lo) / (hi - lo)
        err = np.abs(values[inner] - line)
        worst = int(np.argmax(err))
        if err[worst] > max_error:
            mid = lo + 1 + worst
            keep[mid] = True
            stack += [(lo, mid), (mid, hi)]
    return np.flatnonzero(keep)


def _curve_values(animation: Animation, joint: str) -> tuple[np.ndarray, str]:
    """A joint's values in the file's unit (degrees, or opening fraction for a hand) and the unit code."""
    column = animation.joints[:, JOINT_NAMES.index(joint)]
    if joint in HANDS:
        return column, "1"
    return np.degrees(column), "0"


def to_xar(animation: Animation, *, max_error_deg: float = MAX_ERROR_DEG,
           max_error_hand: float = MAX_ERROR_HAND) -> str:
    """The animation as a Choregraphe ``behavior.xar`` document (a string)."""
    if not (max_error_deg > 0 and max_error_hand > 0):
        raise ValueError("the keyframe tolerances must be > 0")
    if abs(animation.fps - round(animation.fps)) > 1e-9:
        raise AnimationError(f"animation {animation.id!r}: Choregraphe timelines need an integer fps, got {animation.fps}")
    name = _xml_attr(animation.id)
    curves = []
    for joint in JOINT_NAMES:
        values, unit = _curve_values(animation, joint)
        tol = max_error_hand if joint in HANDS else max_error_deg
        keys = []
        for i in reduce_keyframes(values, tol):
            # Values at float32 precision like Choregraphe's own files (9 significant digits).
            keys.append(f'<Key frame="{i + 1}" value="{values[i]:.9g}">'
                        '<Tangent side="left" interpType="linear" abscissaParam="0" ordinateParam="0" />'
                        '<Tangent side="right" interpType="linear" abscissaParam="0" ordinateParam="0" />'
                        "</Key>")
        curves.append(f'<ActuatorCurve name="value" actuator="{joint}" mute="0" unit="{unit}">'
                      + "".join(keys) + "</ActuatorCurve>")
    locks = "".join(f'<Resource name="{j}" type="Lock" timeout="1" />' for j in JOINT_NAMES)
    return (
        '<?xml version="1.0" encoding="UTF-8" ?>'
        f'<ChoregrapheProject xmlns="{_NS}" xar_version="3">'
        '<Box name="root" id="-1" localization="8" tooltip="Root box of Choregraphe&apos;s behavior." x="0" y="0">'
        '<bitmap>media/images/box/root.png</bitmap><script language="4"><content><![CDATA[]]></content></script>'
        + _ios() +
        '<Timeline enable="0"><BehaviorLayer name="behavior_layer1"><BehaviorKeyframe name="keyframe1" index="1"><Diagram>'
        f'<Box name="{name}" id="1" localization="8" tooltip="generated by the REBL CVAE project" x="300" y="300">'
        '<bitmap>media/images/box/movement/move.png</bitmap><script language="4"><content><![CDATA[]]></content></script>'
        + _ios() +
        f'<Timeline enable="1" fps="{int(round(animation.fps))}" start_frame="1" end_frame="-1" size="{animation.n_frames}">'
        '<ActuatorList model="juliette">' + "".join(curves) + "</ActuatorList></Timeline>"
        '<Resource name="Standing" type="Lock" timeout="1" />' + locks + "</Box>"
        '<Link inputowner="1" indexofinput="2" outputowner="0" indexofoutput="2" />'
        '<Link inputowner="0" indexofinput="4" outputowner="1" indexofoutput="4" />'
        "</Diagram></BehaviorKeyframe></BehaviorLayer></Timeline></Box></ChoregrapheProject>\n"
    )


def _ios() -> str:
    return ('<Input name="onLoad" type="1" type_size="1" nature="0" inner="1" tooltip="" id="1" />'
            '<Input name="onStart" type="1" type_size="1" nature="2" inner="0" tooltip="" id="2" />'
            '<Input name="onStop" type="1" type_size="1" nature="3" inner="0" tooltip="" id="3" />'
            '<Output name="onStopped" type="1" type_size="1" nature="1" inner="0" tooltip="" id="4" />')


def _xml_attr(text: str) -> str:
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;"))


def read_xar(path: str | Path, *, animation_id: str | None = None) -> Animation:
    """Read the joint timeline of a ``behavior.xar`` back into frames at its fps.

    Keys are re-interpolated linearly (what our export marks); before a joint's first key and
    after its last it holds that key's value; a joint with no curve stays at StandInit. The first
    timeline with actuator curves is read. LEDs are not in the timeline: they are all 0 (off).
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise AnimationError(f"{path}: not a readable .xar XML file ({exc})") from None
    timeline = next((t for t in root.iter(f"{{{_NS}}}Timeline") if t.find(f".//{{{_NS}}}ActuatorCurve") is not None),
                    None)
    if timeline is None:
        raise AnimationError(f"{path}: no timeline with actuator curves")
    fps = float(timeline.get("fps", FPS))
    curves: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    last_key = 1
    for curve in timeline.iter(f"{{{_NS}}}ActuatorCurve"):
        joint = curve.get("actuator")
        if joint not in JOINT_NAMES:
            continue  # e.g. NAO-only actuators in older projects
        try:
            keys = sorted((int(k.get("frame")), float(k.get("value"))) for k in curve.iter(f"{{{_NS}}}Key"))
        except (TypeError, ValueError):
            raise AnimationError(f"{path}: actuator {joint}: a Key without a numeric frame and value") from None
        if not keys:
            continue
        frames, values = (np.array(x, dtype=np.float64) for x in zip(*keys))
        if curve.get("unit", "0") == "0":
            values = np.radians(values)
        curves[joint] = (frames, values)
        last_key = max(last_key, int(frames[-1]))
    size = int(timeline.get("size") or 0)
    n = size if size > 0 else last_key
    grid = np.arange(1, n + 1, dtype=np.float64)  # Choregraphe frames are 1-based
    joints = np.empty((n, len(JOINT_NAMES)))
    for j, joint in enumerate(JOINT_NAMES):
        if joint in curves:
            joints[:, j] = np.interp(grid, *curves[joint])
        else:
            joints[:, j] = STAND_INIT[joint]
    return Animation(animation_id or path.parent.name, joints, np.zeros((n, len(LED_COLUMNS))), fps,
                     {"source": str(path)})
