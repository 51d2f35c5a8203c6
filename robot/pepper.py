"""Constants of the Pepper robot: joints, limits, StandInit, eye LEDs, mirroring.

The one module that holds these numbers; every other part of the project imports them from here.
Sources:
- joint order, NAOqi limits and StandInit: NAOqi 2.5 documentation as gathered in the REBL-Pepper
  dataset (the column order of ``original_animations/data_raw.csv``);
- maximum joint velocities (rad/s): ``<limit velocity=...>`` of the public ``pepper_description``
  URDF (ros-naoqi/pepper_robot, Apache-2.0), ``pepper1.0_generated_urdf/pepper.urdf``;
- LED devices and groups: NAOqi 2.5 ALLeds documentation.
Plain Python: no Django, no torch, no qi.
"""
from __future__ import annotations

# The 17 joints in the dataset's column order.
JOINT_NAMES: tuple[str, ...] = (
    "HeadPitch", "HeadYaw", "HipPitch", "HipRoll", "KneePitch",
    "LElbowRoll", "LElbowYaw", "LHand", "LShoulderPitch", "LShoulderRoll", "LWristYaw",
    "RElbowRoll", "RElbowYaw", "RHand", "RShoulderPitch", "RShoulderRoll", "RWristYaw",
)

# Full NAOqi limits (radians; LHand/RHand are opening fractions, 0 closed, 1 open).
JOINT_LIMITS: dict[str, tuple[float, float]] = {
    "HeadPitch": (-0.7068583369255066, 0.6370452046394348),
    "HeadYaw": (-2.0856685638427734, 2.0856685638427734),
    "HipPitch": (-1.0384708642959595, 1.0384708642959595),
    "HipRoll": (-0.514872133731842, 0.514872133731842),
    "KneePitch": (-0.514872133731842, 0.514872133731842),
    "LElbowRoll": (-1.5620696544647217, -0.008726646192371845),
    "LElbowYaw": (-2.0856685638427734, 2.0856685638427734),
    "LHand": (0.019999999552965164, 0.9800000190734863),
    "LShoulderPitch": (-2.0856685638427734, 2.0856685638427734),
    "LShoulderRoll": (0.008726646192371845, 1.5620696544647217),
    "LWristYaw": (-1.8238691091537476, 1.8238691091537476),
    "RElbowRoll": (0.008726646192371845, 1.5620696544647217),
    "RElbowYaw": (-2.0856685638427734, 2.0856685638427734),
    "RHand": (0.019999999552965164, 0.9800000190734863),
    "RShoulderPitch": (-2.0856685638427734, 2.0856685638427734),
    "RShoulderRoll": (-1.5620696544647217, -0.008726646192371845),
    "RWristYaw": (-1.8238691091537476, 1.8238691091537476),
}

# The StandInit posture (radians / opening fraction).
STAND_INIT: dict[str, float] = {
    "HeadPitch": -0.2, "HeadYaw": 0.0, "HipPitch": -0.0399996, "HipRoll": 0.0,
    "KneePitch": -0.0099995,
    "LElbowRoll": -0.5225337, "LElbowYaw": -1.2282506, "LHand": 0.6,
    "LShoulderPitch": 1.5596846, "LShoulderRoll": 0.1427103, "LWristYaw": -0.0004972,
    "RElbowRoll": 0.5225337, "RElbowYaw": 1.2282506, "RHand": 0.6,
    "RShoulderPitch": 1.5596846, "RShoulderRoll": -0.1427103, "RWristYaw": 0.0004972,
}

# Maximum joint velocities from pepper.urdf (rad/s; for the hands, opening fraction per second).
MAX_VELOCITY: dict[str, float] = {
    "HeadYaw": 7.33998, "HeadPitch": 9.22756, "HipRoll": 2.27032, "HipPitch": 2.93276,
    "KneePitch": 2.93276,
    "LShoulderPitch": 7.33998, "LShoulderRoll": 9.22756, "LElbowYaw": 7.33998,
    "LElbowRoll": 9.22756, "LWristYaw": 17.3835, "LHand": 12.56,
    "RShoulderPitch": 7.33998, "RShoulderRoll": 9.22756, "RElbowYaw": 7.33998,
    "RElbowRoll": 9.22756, "RWristYaw": 17.3835, "RHand": 12.56,
}

FPS = 25  # the dataset's recording rate, frames per second

EYES = ("R", "L")  # column order within a ring index: right eye first
LEDS_PER_EYE = 8   # on a ring around each eye, at 0, 45, ..., 315 degrees
CHANNELS = ("R", "G", "B")

# The 48 eye-LED columns in the dataset's order: R0R,R0G,R0B,L0R,L0G,L0B,R1R,...,L7B.
LED_COLUMNS: tuple[str, ...] = tuple(
    f"{eye}{k}{ch}" for k in range(LEDS_PER_EYE) for eye in EYES for ch in CHANNELS
)

FEATURE_COLUMNS: tuple[str, ...] = JOINT_NAMES + LED_COLUMNS  # 65 per frame

# The eyes' neutral colour (R, G, B in [0, 1]), shown at rest and faded to after every play so
# that no animation's last colour stays on through the rating that follows: white, the colour
# 27 of the 36 designed REBL-Pepper animations start from (all 48 LED values 1.0 in their first
# frame of ``data_raw.csv``) and NAOqi's default face colour.
NEUTRAL_EYES: tuple[float, float, float] = (1.0, 1.0, 1.0)
NEUTRAL_FADE_S = 0.5  # seconds the eyes take to fade to NEUTRAL_EYES after a play

_EYE_WORD = {"R": "Right", "L": "Left"}


def led_device(eye: str, k: int, channel: str) -> str:
    """NAOqi device of one colour channel of LED ``k`` of ``eye`` ("R" or "L")."""
    colour = {"R": "Red", "G": "Green", "B": "Blue"}[channel]
    return f"Face/Led/{colour}/{_EYE_WORD[eye]}/{45 * k}Deg/Actuator/Value"


def led_group(eye: str, k: int) -> str:
    """NAOqi short name of the RGB group of LED ``k`` of ``eye``, e.g. ``RightFaceLed1``."""
    return f"{_EYE_WORD[eye]}FaceLed{k + 1}"


# Mirroring (the paper's augmentation): swap the left and right arm chains, then invert the sign
# of every arm Roll and Yaw joint; invert HeadYaw and HipRoll. The eye LEDs are left as recorded.
ARM_CHAIN = ("ShoulderPitch", "ShoulderRoll", "ElbowRoll", "ElbowYaw", "WristYaw", "Hand")
MIRROR_SIGN_FLIP_ARM = ("ShoulderRoll", "ElbowRoll", "ElbowYaw", "WristYaw")
MIRROR_SIGN_FLIP_BODY = ("HeadYaw", "HipRoll")
MIRROR_SUFFIX = "_tr"

AUTONOMOUS_ABILITIES = ("BasicAwareness", "BackgroundMovement", "ListeningMovement",
                        "SpeakingMovement")
