"""A simulated Pepper that speaks NAOqi over libqi.

It serves ALMotion, ALLeds, ALRobotPosture, ALAutonomousLife and ALMemory with NAOqi's method names and
argument lists, checks its arguments as NAOqi does (unknown joint or LED names, lists of different
lengths, times not strictly increasing: an error), plays timelines on its own clock in real time
or ``speed`` times faster, and records every call. It can be told to fail: ``drop_after`` seconds
into each ``angleInterpolation`` it drops every connection (and accepts new ones); ``latency``
delays every answer; ``freeze_after`` seconds into each ``angleInterpolation`` it hangs
(:meth:`FakePepper.freeze`: connections stay open, nothing is answered, its clock stops, as a
NAOqi process that is stopped); :meth:`FakePepper.restart` is a reboot on the same port (every
connection dropped, back asleep with autonomous life on). Three more faults of a stop: ``serial``
names services that run one call at a time (a call waits until the one before it, a running
``angleInterpolation`` included, has ended: the stop's ``killTasksUsingResources`` then waits for
the whole motion); ``cancel_delay`` keeps a motion going that many seconds after it was killed (the
kill itself answers at once); ``drop_on`` drops every connection when a call of a method arrives
(``{"ALMotion.rest": 2}``: the first two ``rest`` calls, not executed). :meth:`FakePepper.snapshot`
is its current posture and eye LEDs (the digital twin shown by the viewer page).

Motion between keys is linear here (NAOqi uses smooth curves); timing and values at the keys
are what the tests and the bench check.
"""
from __future__ import annotations

import bisect
import itertools
import math
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from robot.pepper import (AUTONOMOUS_ABILITIES, EYES, JOINT_LIMITS, JOINT_NAMES, LED_COLUMNS,
                          LEDS_PER_EYE, STAND_INIT, led_device, led_group)
from robot.qi_link import Deferred, Host, answer

# NAOqi 2.5 names for groups of joints (ALMotion accepts them wherever a joint name is allowed).
JOINT_CHAINS: dict[str, tuple[str, ...]] = {
    "Body": JOINT_NAMES,
    "Head": ("HeadYaw", "HeadPitch"),
    "LArm": ("LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw", "LHand"),
    "RArm": ("RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw", "RHand"),
    "Leg": ("HipRoll", "HipPitch", "KneePitch"),
}
LIFE_STATES = ("solitary", "interactive", "disabled", "safeguard")
POSTURES = {"StandInit": STAND_INIT, "Stand": STAND_INIT}
POSTURE_SECONDS = 1.0  # how long goToPosture takes at speed 1 (fraction 1.0)


def _led_names() -> dict[str, list[int]]:
    """ALLeds names the fake knows -> the indices into the 48 LED columns they drive."""
    names: dict[str, list[int]] = {}
    for eye in EYES:
        for k in range(LEDS_PER_EYE):
            base = LED_COLUMNS.index(f"{eye}{k}R")
            names[led_group(eye, k)] = [base, base + 1, base + 2]
            for c, ch in enumerate("RGB"):
                names[led_device(eye, k, ch)] = [base + c]
    names["RightFaceLeds"] = [i for i, c in enumerate(LED_COLUMNS) if c[0] == "R"]
    names["LeftFaceLeds"] = [i for i, c in enumerate(LED_COLUMNS) if c[0] == "L"]
    names["FaceLeds"] = list(range(len(LED_COLUMNS)))
    return names


LED_NAMES = _led_names()


def _increasing_times(times: Any, where: str) -> list[float]:
    if not isinstance(times, (list, tuple)) or not times:
        raise ValueError(f"{where}: expected a non-empty list of times")
    values = [float(t) for t in times]
    if values[0] <= 0 or any(b <= a for a, b in zip(values, values[1:])) or not all(map(math.isfinite, values)):
        raise ValueError(f"{where}: times must be positive and strictly increasing")
    return values


@dataclass
class _Track:
    """Keys of one channel on the fake's clock: value ``start`` at ``t0``, then ``keys``."""

    index: int
    start: float
    times: list[float]
    values: list[float]

    def at(self, t: float) -> float:
        i = bisect.bisect_right(self.times, t)  # keys up to t
        if i >= len(self.times):
            return self.values[-1]
        prev_t, prev_v = (self.times[i - 1], self.values[i - 1]) if i else (0.0, self.start)
        return prev_v + (self.values[i] - prev_v) * (t - prev_t) / (self.times[i] - prev_t)


_TASK_IDS = itertools.count(1)


@dataclass(eq=False)  # a task is itself: removed and looked up by identity
class _Task:
    """One running timeline (a motion or an LED fade) with the reply to give at its end."""

    kind: str  # "motion" or "leds"
    tracks: list[_Track]
    t0: float
    end: float  # seconds on the timeline
    reply: Deferred
    resources: set[int] = field(default_factory=set)
    name: str = ""  # the method that started it (what ALMotion.getTaskList names)
    id: int = field(default_factory=lambda: next(_TASK_IDS))


class FakePepper:
    """The simulated robot. ``serve(url)`` starts it; ``close()`` stops it."""

    def __init__(self, speed: float = 1.0, latency: float = 0.0, drop_after: float | None = None,
                 freeze_after: float | None = None, serial: tuple[str, ...] = (), cancel_delay: float = 0.0,
                 drop_on: dict[str, int] | None = None):
        if not speed > 0:
            raise ValueError(f"speed must be positive, got {speed!r}")
        if cancel_delay < 0:
            raise ValueError(f"cancel_delay must not be negative, got {cancel_delay!r}")
        unknown = set(serial) - set(SERVICES)
        if unknown:
            raise ValueError(f"serial: unknown services {sorted(unknown)}; known: {sorted(SERVICES)}")
        self.speed = speed
        self.latency = latency
        self.drop_after = drop_after
        self.freeze_after = freeze_after
        self.serial = tuple(serial)
        self.cancel_delay = cancel_delay  # wall-clock seconds a killed motion keeps going
        self.drop_on = dict(drop_on or {})  # "Service.method" -> connections still to drop on it
        self._queues: dict[str, queue.Queue] = {}  # the serial services' calls, in order
        self.memory_missing: set[str] = set()  # ALMemory keys not raised yet (as after a boot)
        self.frozen = False
        self._unanswered: list[Deferred] = []  # replies a frozen robot never gives (kept alive:
        # a dropped qi.Promise would answer with an error)
        self.joints = [STAND_INIT[n] for n in JOINT_NAMES]
        self.leds = [0.0] * len(LED_COLUMNS)
        self.stiffness = [0.0] * len(JOINT_NAMES)
        self.awake = False
        self.life_state = "solitary"
        self.abilities = {a: True for a in AUTONOMOUS_ABILITIES}
        self.calls: list[dict[str, Any]] = []
        # Timelines played to their end: wall-clock start and end (time.monotonic) and the
        # nominal wall-clock length (timeline seconds / speed).
        self.finished: list[dict[str, Any]] = []
        self._tasks: list[_Task] = []
        self._lock = threading.RLock()
        self._wake = threading.Condition(self._lock)
        self._host = Host()
        self._running = False
        self._clock: threading.Thread | None = None
        self.endpoint = ""
        self.listening = threading.Event()  # cleared while a dropped robot is coming back

    # --- lifecycle ------------------------------------------------------------------------
    def serve(self, url: str = "tcp://127.0.0.1:0") -> str:
        """Listen on ``url`` and serve the five NAOqi services; returns the bound endpoint."""
        for name, service in SERVICES.items():
            self._host.register(name, service(self))
        self.endpoint = self._host.listen(url)
        self.listening.set()
        self._running = True
        self._clock = threading.Thread(target=self._run_clock, name="fake-pepper-clock", daemon=True)
        self._clock.start()
        return self.endpoint

    def close(self) -> None:
        with self._lock:
            self._running = False
            for task in self._tasks:
                task.reply.set_error("robot shut down")
            self._tasks.clear()
            for reply in self._unanswered:
                reply.set_error("robot shut down")
            self._unanswered.clear()
            self._wake.notify_all()
            for q in self._queues.values():
                q.put(None)
        self._host.close()
        if self._clock:
            self._clock.join(timeout=2)

    def drop_connections(self) -> None:
        """Cut every client off (their pending calls fail), then accept new connections."""
        self.listening.clear()
        self._host.drop()
        self.listening.set()
        with self._lock:
            self._tasks.clear()  # what was playing stops, as when a robot loses its session

    def freeze(self) -> None:
        """Hang: every call from now on is recorded and never answered, nothing moves."""
        with self._lock:
            self.frozen = True

    def thaw(self) -> None:
        """Answer new calls again (those swallowed while frozen stay unanswered)."""
        with self._lock:
            self.frozen = False
            self._wake.notify_all()

    def restart(self) -> None:
        """A reboot on the same port: every connection dropped, what played stops, and the robot
        comes back asleep (stiffness off) with autonomous life ``solitary`` and its abilities on."""
        with self._lock:
            self.frozen = False
            self.awake = False
            self.stiffness = [0.0] * len(JOINT_NAMES)
            self.life_state = "solitary"
            self.abilities = {a: True for a in AUTONOMOUS_ABILITIES}
        self.drop_connections()

    # --- what it exposes --------------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        """Current posture (joint -> radians), the 48 LED values, and whether it is playing."""
        with self._lock:
            return {"posture": dict(zip(JOINT_NAMES, self.joints)), "leds": list(self.leds),
                    "playing": any(t.kind == "motion" for t in self._tasks), "awake": self.awake,
                    "life_state": self.life_state, "calls": len(self.calls)}

    def calls_to(self, method: str) -> list[dict[str, Any]]:
        """The recorded calls of one method (``"ALMotion.angleInterpolation"``)."""
        with self._lock:
            return [c for c in self.calls if f"{c['service']}.{c['method']}" == method]

    # --- the clock ------------------------------------------------------------------------
    def _now(self) -> float:
        """Seconds on the robot's timeline clock (``speed`` times wall-clock)."""
        return time.monotonic() * self.speed

    def _start(self, kind: str, tracks: list[_Track], end: float, name: str = "") -> Deferred:
        reply = Deferred()
        with self._lock:
            resources = {tr.index for tr in tracks}
            for other in [t for t in self._tasks if t.kind == kind and t.resources & resources]:
                other.tracks = [tr for tr in other.tracks if tr.index not in resources]
            self._tasks.append(_Task(kind, tracks, self._now(), end, reply, resources, name))
            self._wake.notify_all()
        return reply

    def _run_clock(self) -> None:
        # Update the posture and LEDs every 5 ms of wall time while anything plays; reply to
        # each task when its timeline ends.
        with self._lock:
            while self._running:
                if not self._tasks or self.frozen:
                    self._wake.wait(0.5)
                    continue
                now = self._now()
                for task in list(self._tasks):
                    t = now - task.t0
                    target = self.joints if task.kind == "motion" else self.leds
                    for tr in task.tracks:
                        target[tr.index] = tr.at(t)
                    if t >= task.end:
                        self._tasks.remove(task)
                        self.finished.append({"kind": task.kind, "start": task.t0 / self.speed,
                                              "end": time.monotonic(), "nominal": task.end / self.speed})
                        task.reply.set_value(None)
                self._wake.wait(0.005)

    def _cancel(self, kind: str, indices: set[int] | None = None) -> None:
        if kind == "motion" and self.cancel_delay > 0:  # a robot slow to cancel: it keeps moving a while
            with self._lock:
                doomed = [t for t in self._tasks if t.kind == kind and (indices is None or t.resources & indices)]
            timer = threading.Timer(self.cancel_delay, self._end_tasks, (doomed,))  # not a motion started since
            timer.daemon = True
            timer.start()
            return
        self._cancel_now(kind, indices)

    def _cancel_now(self, kind: str, indices: set[int] | None = None) -> None:
        with self._lock:
            self._end_tasks([t for t in self._tasks if t.kind == kind and (indices is None or t.resources & indices)])

    def _end_tasks(self, tasks: list[_Task]) -> None:
        with self._lock:
            for task in tasks:
                if task in self._tasks:
                    self._tasks.remove(task)
                    task.reply.set_value(None)  # a killed task returns, as in NAOqi

    def _record(self, service: str, method: str, args: tuple) -> None:
        with self._lock:
            self.calls.append({"t": time.monotonic(), "service": service, "method": method, "args": args})

    def _serve(self, service: str, method: str, args: tuple, fn: Callable[[], Any]) -> Any:
        self._record(service, method, args)
        with self._lock:
            if self.frozen:
                self._unanswered.append(Deferred())
                return self._unanswered[-1].future
            if self.drop_on.get(f"{service}.{method}", 0) > 0:
                # The connection goes as the call arrives; the call is not executed.
                self.drop_on[f"{service}.{method}"] -= 1
                threading.Thread(target=self.drop_connections, daemon=True).start()
                self._unanswered.append(Deferred())
                return self._unanswered[-1].future
        if service in self.serial:
            return self._enqueue(service, fn, f"{service}::{method}")
        return answer(fn, f"{service}::{method}", self.latency)

    def _enqueue(self, service: str, fn: Callable[[], Any], where: str) -> Any:
        """Run ``fn`` after every earlier call of ``service`` has ended (its reply given)."""
        reply = Deferred()
        with self._lock:
            if service not in self._queues:
                self._queues[service] = queue.Queue()
                threading.Thread(target=self._run_serial, args=(self._queues[service],),
                                 name=f"fake-pepper-{service}", daemon=True).start()
            self._queues[service].put((fn, where, reply))
        return reply.future

    def _run_serial(self, calls: queue.Queue) -> None:
        while (item := calls.get()) is not None:
            fn, where, reply = item
            future = answer(fn, where, self.latency)
            future.wait()  # one call at a time: the next waits for this one's end
            if future.hasError():
                reply.set_error(future.error())
            else:
                reply.set_value(future.value())

    # --- behaviour behind the services --------------------------------------------------------
    def joint_indices(self, names: Any, where: str) -> list[int]:
        names = [names] if isinstance(names, str) else names
        if not isinstance(names, (list, tuple)) or not names:
            raise ValueError(f"{where}: expected a joint name or a list of joint names")
        out: list[int] = []
        for name in names:
            if name in JOINT_CHAINS:
                out += [JOINT_NAMES.index(n) for n in JOINT_CHAINS[name]]
            elif name in JOINT_LIMITS:
                out.append(JOINT_NAMES.index(name))
            else:
                raise ValueError(f"{where}: unknown joint name {name!r}")
        return out

    def angle_interpolation(self, names: Any, angle_lists: Any, time_lists: Any, is_absolute: Any) -> Deferred:
        where = "angleInterpolation"
        if not isinstance(is_absolute, bool):
            raise ValueError(f"{where}: isAbsolute must be a bool")
        single = isinstance(names, str)
        indices = self.joint_indices(names, where)
        if single:  # one joint: angleLists and timeLists may be flat lists or numbers
            angle_lists = [angle_lists if isinstance(angle_lists, (list, tuple)) else [angle_lists]]
            time_lists = [time_lists if isinstance(time_lists, (list, tuple)) else [time_lists]]
        if not isinstance(angle_lists, (list, tuple)) or not isinstance(time_lists, (list, tuple)):
            raise ValueError(f"{where}: angleLists and timeLists must be lists")
        if not (len(indices) == len(angle_lists) == len(time_lists)):
            raise ValueError(f"{where}: {len(indices)} joint names but {len(angle_lists)} angle lists "
                             f"and {len(time_lists)} time lists")
        tracks = []
        with self._lock:
            for idx, angles, times in zip(indices, angle_lists, time_lists):
                name = JOINT_NAMES[idx]
                angles = angles if isinstance(angles, (list, tuple)) else [angles]
                times = _increasing_times(times if isinstance(times, (list, tuple)) else [times], f"{where} ({name})")
                if len(angles) != len(times):
                    raise ValueError(f"{where} ({name}): {len(angles)} angles but {len(times)} times")
                lo, hi = JOINT_LIMITS[name]
                base = 0.0 if is_absolute else self.joints[idx]
                values = [min(hi, max(lo, base + float(a))) for a in angles]  # NAOqi clamps to limits
                tracks.append(_Track(idx, self.joints[idx], times, values))
        reply = self._start("motion", tracks, max(tr.times[-1] for tr in tracks), "angleInterpolation")
        for after, fault in ((self.drop_after, self.drop_connections), (self.freeze_after, self.freeze)):
            if after is not None:
                timer = threading.Timer(after, fault)
                timer.daemon = True
                timer.start()
        return reply

    def go_to(self, posture: dict[str, float], seconds: float) -> Deferred:
        with self._lock:
            tracks = [_Track(i, self.joints[i], [seconds], [posture[n]]) for i, n in enumerate(JOINT_NAMES)]
        return self._start("motion", tracks, seconds, "goToPosture")

    def fade_list(self, name: Any, colours: Any, times: Any) -> Deferred:
        where = "fadeListRGB"
        if name not in LED_NAMES:
            raise ValueError(f"{where}: unknown LED or group name {name!r}")
        if not isinstance(colours, (list, tuple)) or not isinstance(times, (list, tuple)):
            raise ValueError(f"{where}: rgbList and timeList must be lists")
        if len(colours) != len(times):
            raise ValueError(f"{where}: {len(colours)} colours but {len(times)} times")
        times = _increasing_times(times, where)
        channels = LED_NAMES[name]
        with self._lock:
            tracks = []
            for i in channels:
                shift = 16 - 8 * (LED_COLUMNS[i][-1] == "G") - 16 * (LED_COLUMNS[i][-1] == "B")
                values = [((int(c) >> shift) & 0xFF) / 255 for c in colours]
                tracks.append(_Track(i, self.leds[i], times, values))
        return self._start("leds", tracks, times[-1])


class _Service:
    """Base of the four services: each public method records the call and answers like NAOqi."""

    name = ""

    def __init__(self, robot: FakePepper):
        self._robot = robot

    def _do(self, method: str, args: tuple, fn: Callable[[], Any]) -> Any:
        return self._robot._serve(self.name, method, args, fn)


class ALMotion(_Service):
    name = "ALMotion"

    def angleInterpolation(self, names, angleLists, timeLists, isAbsolute):
        return self._do("angleInterpolation", (names, angleLists, timeLists, isAbsolute),
                        lambda: self._robot.angle_interpolation(names, angleLists, timeLists, isAbsolute))

    def setAngles(self, names, angles, fractionMaxSpeed):
        def run():
            r = self._robot
            indices = r.joint_indices(names, "setAngles")
            values = angles if isinstance(angles, (list, tuple)) else [angles] * len(indices)
            if len(values) != len(indices):
                raise ValueError(f"setAngles: {len(indices)} joint names but {len(values)} angles")
            with r._lock:
                for i, v in zip(indices, values):
                    lo, hi = JOINT_LIMITS[JOINT_NAMES[i]]
                    r.joints[i] = min(hi, max(lo, float(v)))
        return self._do("setAngles", (names, angles, fractionMaxSpeed), run)

    def getAngles(self, names, useSensors):
        def run():
            indices = self._robot.joint_indices(names, "getAngles")
            with self._robot._lock:
                return [self._robot.joints[i] for i in indices]
        return self._do("getAngles", (names, useSensors), run)

    def setStiffnesses(self, names, stiffnesses):
        def run():
            indices = self._robot.joint_indices(names, "setStiffnesses")
            values = stiffnesses if isinstance(stiffnesses, (list, tuple)) else [stiffnesses] * len(indices)
            for i, v in zip(indices, values):
                self._robot.stiffness[i] = float(v)
        return self._do("setStiffnesses", (names, stiffnesses), run)

    def wakeUp(self):
        def run():
            self._robot.awake = True
            self._robot.stiffness = [1.0] * len(JOINT_NAMES)
        return self._do("wakeUp", (), run)

    def rest(self):
        def run():
            self._robot._cancel_now("motion")  # the rest posture supersedes any motion, as in NAOqi
            self._robot.awake = False
            self._robot.stiffness = [0.0] * len(JOINT_NAMES)
        return self._do("rest", (), run)

    def getStiffnesses(self, jointName):
        def run():
            indices = self._robot.joint_indices(jointName, "getStiffnesses")
            return [self._robot.stiffness[i] for i in indices]
        return self._do("getStiffnesses", (jointName,), run)

    def getTaskList(self):
        def run():
            # NAOqi: one [name, motionID] per motion task that runs (LED fades are ALLeds').
            with self._robot._lock:
                return [[t.name, t.id] for t in self._robot._tasks if t.kind == "motion"]
        return self._do("getTaskList", (), run)

    def robotIsWakeUp(self):
        return self._do("robotIsWakeUp", (), lambda: self._robot.awake)

    def killAll(self):
        return self._do("killAll", (), lambda: self._robot._cancel("motion"))

    def killTasksUsingResources(self, resourceNames):
        return self._do("killTasksUsingResources", (resourceNames,), lambda: self._robot._cancel(
            "motion", set(self._robot.joint_indices(resourceNames, "killTasksUsingResources"))))


class ALLeds(_Service):
    name = "ALLeds"

    def fadeListRGB(self, name, rgbList, timeList):
        return self._do("fadeListRGB", (name, rgbList, timeList),
                        lambda: self._robot.fade_list(name, rgbList, timeList))

    def fadeRGB(self, name, red, green, blue, duration):
        colour = (round(float(red) * 255) << 16) | (round(float(green) * 255) << 8) | round(float(blue) * 255)
        return self._do("fadeRGB", (name, red, green, blue, duration),
                        lambda: self._robot.fade_list(name, [colour], [max(float(duration), 1e-3)]))

    def reset(self, name):
        def run():
            if name not in LED_NAMES:
                raise ValueError(f"reset: unknown LED or group name {name!r}")
            self._robot._cancel("leds", set(LED_NAMES[name]))
            with self._robot._lock:
                for i in LED_NAMES[name]:
                    self._robot.leds[i] = 1.0  # NAOqi's default face colour is white
        return self._do("reset", (name,), run)

    def getIntensity(self, name):
        def run():
            if name not in LED_NAMES or len(LED_NAMES[name]) != 1:
                raise ValueError(f"getIntensity: unknown LED device {name!r}")
            return self._robot.leds[LED_NAMES[name][0]]
        return self._do("getIntensity", (name,), run)


class ALRobotPosture(_Service):
    name = "ALRobotPosture"

    def goToPosture(self, postureName, maxSpeedFraction):
        def run():
            if postureName not in POSTURES:
                raise ValueError(f"goToPosture: unknown posture {postureName!r}; known: {sorted(POSTURES)}")
            fraction = min(1.0, max(0.05, float(maxSpeedFraction)))
            reply = self._robot.go_to(POSTURES[postureName], POSTURE_SECONDS / fraction)
            done = Deferred()
            reply.future.then(lambda f: done.set_value(True))  # goToPosture returns True on success
            return done
        return self._do("goToPosture", (postureName, maxSpeedFraction), run)

    def getPosture(self):
        def run():
            r = self._robot
            with r._lock:
                at_stand = all(abs(r.joints[i] - STAND_INIT[n]) < 0.02 for i, n in enumerate(JOINT_NAMES))
            return "StandInit" if at_stand else "Unknown"
        return self._do("getPosture", (), run)


class ALAutonomousLife(_Service):
    name = "ALAutonomousLife"

    def setState(self, state):
        def run():
            if state not in LIFE_STATES:
                raise ValueError(f"setState: unknown state {state!r}; known: {list(LIFE_STATES)}")
            self._robot.life_state = state
        return self._do("setState", (state,), run)

    def getState(self):
        return self._do("getState", (), lambda: self._robot.life_state)

    def setAutonomousAbilityEnabled(self, abilityName, enabled):
        def run():
            if abilityName not in self._robot.abilities:
                raise ValueError(f"setAutonomousAbilityEnabled: unknown ability {abilityName!r}")
            self._robot.abilities[abilityName] = bool(enabled)
        return self._do("setAutonomousAbilityEnabled", (abilityName, enabled), run)

    def getAutonomousAbilityEnabled(self, abilityName):
        def run():
            if abilityName not in self._robot.abilities:
                raise ValueError(f"getAutonomousAbilityEnabled: unknown ability {abilityName!r}")
            return self._robot.abilities[abilityName]
        return self._do("getAutonomousAbilityEnabled", (abilityName,), run)


class ALMemory(_Service):
    """The two keys the robot layer reads: ALMotion's ``robotIsWakeUp`` and ALAutonomousLife's
    ``AutonomousLife/State``."""

    name = "ALMemory"

    def _value(self, key: Any) -> Any:
        values = {"robotIsWakeUp": self._robot.awake, "AutonomousLife/State": self._robot.life_state}
        if key not in values or key in self._robot.memory_missing:
            raise ValueError(f"getData: there is no key {key!r} in ALMemory")
        return values[key]

    def getData(self, key):
        return self._do("getData", (key,), lambda: self._value(key))

    def getListData(self, keys):
        def run():
            if not isinstance(keys, (list, tuple)):
                raise ValueError("getListData: expected a list of keys")
            return [self._value(k) for k in keys]
        return self._do("getListData", (keys,), run)


SERVICES: dict[str, type[_Service]] = {"ALMotion": ALMotion, "ALLeds": ALLeds, "ALRobotPosture": ALRobotPosture,
                                       "ALAutonomousLife": ALAutonomousLife, "ALMemory": ALMemory}
