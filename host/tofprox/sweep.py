# SPDX-License-Identifier: MIT
"""Reference sweep: grid, serpentine plan, envelope guard, duration estimate, capture loop.

A sweep samples a regular grid over some joints (the paper: q4, q5, q6 in π/12 steps, 2,304
poses) with the other joints held at a base pose, takes ``n_frames`` histograms per pose and
writes them to a :class:`~tofprox.store.CaptureStore`, one transaction per pose.

Safety: :func:`check_plan` refuses the whole plan before any motion if a single target, the
base pose or the robot's current position lies outside the configured :class:`Envelope`, or if
speed / acceleration exceed the envelope's caps. ``moveJ`` moves every joint monotonically from
start to target, so when both ends of a move lie inside the (box) envelope the whole path does.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Callable, Iterator, Sequence

import numpy as np

from tofprox.errors import ConfigError, DeviceError, RobotError
from tofprox.interfaces import Clock, ChannelHistogram, Robot, Sensor
from tofprox.timesync import ClockSync

#: Largest grid a sweep accepts (10^6 poses at a few seconds each is weeks of robot time).
MAX_POSES = 1_000_000

__all__ = [
    "Grid",
    "Envelope",
    "SweepSettings",
    "SweepPlan",
    "make_plan",
    "check_plan",
    "serpentine",
    "move_time",
    "capture_frames",
    "check_held",
    "run_sweep",
]


@dataclass(frozen=True)
class Grid:
    """A regular grid over some joints.

    Attributes
    ----------
    joints:
        0-based joint indices sampled (the paper: ``(3, 4, 5)`` = q4, q5, q6).
    start, step:
        Per sampled joint, the first value and the increment, rad.
    count:
        Per sampled joint, the number of values.
    base_q:
        ``(6,)`` joint angles, rad, of the joints that are not sampled (the sampled entries are
        overwritten).
    """

    joints: tuple[int, ...]
    start: tuple[float, ...]
    step: tuple[float, ...]
    count: tuple[int, ...]
    base_q: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.joints)
        if not (len(self.start) == len(self.step) == len(self.count) == n) or n == 0:
            raise ConfigError("grid: joints, start, step and count must have the same length ≥ 1")
        if len(set(self.joints)) != n or not all(0 <= j < 6 for j in self.joints):
            raise ConfigError(f"grid: joints {self.joints} must be distinct indices 0..5")
        if any(c < 1 for c in self.count) or any(s <= 0 for s in self.step):
            raise ConfigError("grid: every count must be ≥ 1 and every step > 0")
        if len(self.base_q) != 6:
            raise ConfigError("grid: base_q needs 6 joint angles")

    @classmethod
    def from_range(cls, joints: Sequence[int], lo: Sequence[float], hi: Sequence[float],
                   step: Sequence[float], base_q: Sequence[float]) -> "Grid":
        """Grid from inclusive ranges ``lo..hi`` (rad) in ``step`` (rad) increments."""
        counts = []
        for j, a, b, s in zip(joints, lo, hi, step, strict=True):
            where = f"grid: joint q{int(j) + 1}"
            if not all(math.isfinite(x) for x in (a, b, s)):
                raise ConfigError(f"{where}: start, stop and step must be finite numbers",
                                  "give finite angles in degrees")
            if s <= 0:
                raise ConfigError(f"{where}: step {math.degrees(s):g}° must be greater than 0",
                                  "give a positive step_deg (the paper uses 5°)")
            n = (b - a) / s
            if n < -1e-9 or abs(n - round(n)) > 1e-6:
                raise ConfigError(f"{where}: the range {math.degrees(a):g}°..{math.degrees(b):g}° "
                                  f"is not a whole number of {math.degrees(s):g}° steps",
                                  "make stop − start a multiple of the step, with stop ≥ start")
            if n > 1e6:
                raise ConfigError(f"{where}: {int(n) + 1} poses along one joint is not a sweep",
                                  "use a larger step_deg")
            counts.append(int(round(n)) + 1)
        if math.prod(counts) > MAX_POSES:
            raise ConfigError(f"grid: {math.prod(counts)} poses is more than a sweep can visit "
                              f"(limit {MAX_POSES})", "use larger steps or smaller ranges")
        return cls(tuple(int(j) for j in joints), tuple(float(x) for x in lo),
                   tuple(float(x) for x in step), tuple(counts), tuple(float(x) for x in base_q))

    @property
    def n_poses(self) -> int:
        return math.prod(self.count)

    def q_of(self, pose_index: int) -> np.ndarray:
        """Joint angles ``(6,)`` rad of pose ``pose_index`` (row-major over the grid)."""
        idx = np.unravel_index(pose_index, self.count)
        q = np.array(self.base_q, dtype=np.float64)
        for j, i, a, s in zip(self.joints, idx, self.start, self.step):
            q[j] = a + int(i) * s
        return q

    def to_meta(self) -> dict:
        """The store / model metadata form (APIS.md): joints, start, step, count, base_q."""
        return {"joints": list(self.joints), "start": list(self.start), "step": list(self.step),
                "count": list(self.count), "base_q": list(self.base_q)}


@dataclass(frozen=True)
class Envelope:
    """The joint box the robot may move in, and the motion caps.

    Attributes
    ----------
    q_min, q_max:
        ``(6,)`` joint limits, rad (inclusive).
    max_speed:
        Largest allowed joint speed, rad/s.
    max_accel:
        Largest allowed joint acceleration, rad/s².
    """

    q_min: tuple[float, ...]
    q_max: tuple[float, ...]
    max_speed: float
    max_accel: float

    def __post_init__(self) -> None:
        if len(self.q_min) != 6 or len(self.q_max) != 6:
            raise ConfigError("envelope: q_min and q_max need 6 joint angles each")
        if any(a > b for a, b in zip(self.q_min, self.q_max)):
            raise ConfigError("envelope: q_min must be ≤ q_max for every joint")
        # 3.14 rad/s and 40 rad/s² are ur_rtde's own moveJ limits (it throws beyond them).
        if not (0 < self.max_speed <= 3.14 and 0 < self.max_accel <= 40.0):
            raise ConfigError("envelope: max_speed must be in (0, 3.14] rad/s and max_accel in "
                              "(0, 40] rad/s² (the UR joint limits ur_rtde enforces)")

    def violations(self, q: Sequence[float], tol: float = 1e-9) -> list[str]:
        """Human-readable list of the joints of ``q`` outside the envelope (empty if inside)."""
        out = []
        for j, (x, lo, hi) in enumerate(zip(q, self.q_min, self.q_max)):
            if not (lo - tol <= x <= hi + tol):
                out.append(f"q{j + 1}={math.degrees(x):.2f}° outside "
                           f"[{math.degrees(lo):.2f}°, {math.degrees(hi):.2f}°]")
        return out

    def check(self, q: Sequence[float], what: str = "target") -> None:
        """Raise :class:`RobotError` if ``q`` lies outside the envelope."""
        bad = self.violations(q)
        if bad:
            raise RobotError(f"{what} outside the envelope: {'; '.join(bad)}",
                             "fix the grid/base pose or widen [envelope] in the config; "
                             "nothing was moved")

    def to_meta(self) -> dict:
        return {"q_min": list(self.q_min), "q_max": list(self.q_max),
                "max_speed": self.max_speed, "max_accel": self.max_accel}


@dataclass(frozen=True)
class SweepSettings:
    """How each pose is visited and captured.

    Attributes
    ----------
    speed, accel:
        moveJ speed (rad/s) and acceleration (rad/s²).
    settle_s:
        Wait after each move before the first frame may start, s.
    n_frames:
        Measurements per pose (the paper: 50); each gives one histogram of every recorded
        channel.
    channel:
        The detection channel (1..9 = zones; the paper uses one zone, 5): the model a plain
        ``build-model`` builds, and what ``live`` watches by default.
    channels:
        The channels recorded at every pose (0 = reference, 1..9 = zones), ``channel`` among
        them; None = ``channel`` alone. ``tofprox sweep`` records all nine zones by default
        ([sweep].channels), so one sweep gives a model per zone.
    frame_rate_hz:
        Expected frame rate, for the duration estimate only (the paper: 3.5 FPS).
    position_tol:
        Largest allowed |q_actual − q_target| after settling, rad.
    """

    speed: float = 0.5
    accel: float = 0.5
    settle_s: float = 0.5
    n_frames: int = 50
    channel: int = 5
    frame_rate_hz: float = 3.5
    position_tol: float = 0.01
    channels: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        finite = all(math.isfinite(float(x)) for x in (self.speed, self.accel, self.settle_s,
                                                        self.frame_rate_hz, self.position_tol))
        if not finite or self.speed <= 0 or self.accel <= 0 or self.position_tol <= 0:
            raise ConfigError("sweep: speed, accel and position_tol must be finite and > 0",
                              "fix [sweep] in the config")
        if self.n_frames < 1 or self.settle_s < 0 or self.frame_rate_hz <= 0:
            raise ConfigError("sweep: n_frames ≥ 1, settle_s ≥ 0 and frame_rate_hz > 0 "
                              "required")
        if not 0 <= self.channel <= 9:
            raise ConfigError(f"sweep: channel {self.channel} is not 0..9")
        if self.channels is not None:
            chans = list(self.channels)
            if not chans or len(set(chans)) != len(chans) or not all(0 <= c <= 9 for c in chans):
                raise ConfigError(f"sweep: channels {chans} must be distinct channels 0..9",
                                  "e.g. [sweep].channels = [1, 2, 3, 4, 5, 6, 7, 8, 9]")
            if self.channel not in chans:
                raise ConfigError(f"sweep: the detection channel {self.channel} is not among "
                                  f"the recorded channels {chans}",
                                  "add it to [sweep].channels, or set [sensor].channel to one "
                                  "of them")

    @property
    def recorded(self) -> tuple[int, ...]:
        """The channels recorded at every pose, ascending."""
        return tuple(sorted(self.channels)) if self.channels is not None else (self.channel,)


@dataclass
class SweepPlan:
    """The poses of a sweep in visiting order, with the settings and envelope."""

    grid: Grid
    envelope: Envelope
    settings: SweepSettings
    order: list[int] = field(default_factory=list)

    def estimate_s(self, start_q: Sequence[float] | None = None,
                   skip: set[int] | frozenset = frozenset(), speed_fraction: float = 1.0) -> float:
        """Estimated duration, s: moves (trapezoidal profile), settling and frame capture.

        ``speed_fraction`` (0..1] is the speed the controller runs trajectories at (a UR's
        speed slider × speed scaling): move times are divided by it.
        """
        if not 0 < speed_fraction <= 1:
            raise ValueError(f"speed_fraction {speed_fraction} is not in (0, 1]")
        s = self.settings
        todo = [i for i in self.order if i not in skip]
        if not todo:
            return 0.0
        qs = np.stack([self.grid.q_of(i) for i in todo])
        prev = np.vstack([np.asarray(start_q if start_q is not None else qs[0])[None], qs[:-1]])
        moves = sum(move_time(float(np.max(np.abs(b - a))), s.speed, s.accel)
                    for a, b in zip(prev, qs))
        per_pose = s.settle_s + (s.n_frames + 1) / s.frame_rate_hz  # +1: discarded partial frame
        return moves / speed_fraction + len(todo) * per_pose

    def describe(self, start_q: Sequence[float] | None = None,
                 skip: set[int] | frozenset = frozenset()) -> str:
        """A human-readable plan summary for ``--dry-run``."""
        g, e, s = self.grid, self.envelope, self.settings
        lines = [f"grid: {g.n_poses} poses over joints "
                 + ", ".join(f"q{j + 1}" for j in g.joints)]
        for j, a, st, c in zip(g.joints, g.start, g.step, g.count):
            lines.append(f"  q{j + 1}: {math.degrees(a):.2f}° .. "
                         f"{math.degrees(a + (c - 1) * st):.2f}° step {math.degrees(st):.2f}° "
                         f"({c} values)")
        lines.append("base pose (deg): " + ", ".join(f"{math.degrees(x):.1f}" for x in g.base_q))
        lines.append("envelope (deg):")
        for j, (lo, hi) in enumerate(zip(e.q_min, e.q_max)):
            lines.append(f"  q{j + 1}: [{math.degrees(lo):.1f}, {math.degrees(hi):.1f}]")
        lines.append(f"motion: speed {s.speed} rad/s (cap {e.max_speed}), accel {s.accel} "
                     f"rad/s² (cap {e.max_accel}), settle {s.settle_s} s, serpentine order")
        chans = (f"channel {s.channel}" if len(s.recorded) == 1 else
                 f"channels {', '.join(map(str, s.recorded))} (detection channel {s.channel})")
        lines.append(f"capture: {s.n_frames} frames per pose of {chans}, ≈{s.frame_rate_hz} FPS")
        todo = len([i for i in self.order if i not in skip])
        est = self.estimate_s(start_q, skip)
        lines.append(f"to do: {todo} of {g.n_poses} poses, estimated {est / 3600:.2f} h "
                     f"({est:.0f} s)")
        return "\n".join(lines)


def serpentine(count: Sequence[int]) -> list[tuple[int, ...]]:
    """Grid indices in boustrophedon order: consecutive entries differ by one step of one joint.

    The last joint varies fastest; every inner sweep runs in the direction opposite to the
    previous one.
    """
    if len(count) == 1:
        return [(i,) for i in range(count[0])]
    inner = serpentine(count[1:])
    out: list[tuple[int, ...]] = []
    for i in range(count[0]):
        seq = inner if i % 2 == 0 else inner[::-1]
        out.extend((i, *t) for t in seq)
    return out


def make_plan(grid: Grid, envelope: Envelope, settings: SweepSettings) -> SweepPlan:
    """Plan the sweep (serpentine over ``grid``); pose 0 = J_1 = every joint at its start."""
    order = [int(np.ravel_multi_index(t, grid.count)) for t in serpentine(grid.count)]
    return SweepPlan(grid, envelope, settings, order)


def check_plan(plan: SweepPlan, current_q: Sequence[float] | None = None) -> None:
    """Refuse the plan before any motion if anything lies outside the envelope or the caps.

    Raises :class:`RobotError` naming every offending target (first few) and the fix.
    """
    e, s = plan.envelope, plan.settings
    if s.speed <= 0 or s.speed > e.max_speed:
        raise RobotError(f"speed {s.speed} rad/s is outside (0, {e.max_speed}] (envelope cap)",
                         "lower [sweep].speed or raise [envelope].max_speed")
    if s.accel <= 0 or s.accel > e.max_accel:
        raise RobotError(f"accel {s.accel} rad/s² is outside (0, {e.max_accel}] (envelope cap)",
                         "lower [sweep].accel or raise [envelope].max_accel")
    e.check(plan.grid.base_q, "base pose")
    bad = []
    for i in plan.order:
        v = e.violations(plan.grid.q_of(i))
        if v:
            bad.append(f"pose {i}: {', '.join(v)}")
    if bad:
        more = f" (and {len(bad) - 5} more)" if len(bad) > 5 else ""
        raise RobotError(f"{len(bad)} sweep targets lie outside the envelope: "
                         + "; ".join(bad[:5]) + more,
                         "fix [grid] or widen [envelope] in the config; nothing was moved")
    if current_q is not None:
        e.check(current_q, "the robot's current position")


def move_time(distance: float, speed: float, accel: float) -> float:
    """Duration, s, of a trapezoidal (or triangular) profile over ``distance`` rad."""
    if distance <= 0:
        return 0.0
    if distance >= speed * speed / accel:
        return distance / speed + speed / accel
    return 2.0 * math.sqrt(distance / accel)


def capture_frames(frames: Iterator[ChannelHistogram], n: int, channel: int | Sequence[int],
                   not_before: float, sync: ClockSync,
                   boot_counter: int) -> list[ChannelHistogram]:
    """The histograms of the next ``n`` measurements whose capture started at or after
    ``not_before``: ``n`` of ``channel``, or, for several channels, ``n`` of each (every
    measurement complete: a measurement missing one of them is skipped), in arrival order.

    Measurements started earlier (e.g. during the move) are discarded. Start times are the
    device ``t_start_us`` mapped to host time by ``sync``, updated with every histogram of the
    lowest channel asked for (the first of a measurement to arrive; pass the ``latency_s`` of
    that channel). Raises :class:`DeviceError` when the device rebooted (boot counter changed),
    stopped sending, or keeps sending measurements without one of the channels.
    """
    wanted = ((int(channel),) if isinstance(channel, (int, np.integer))
              else tuple(sorted({int(c) for c in channel})))
    got: list[ChannelHistogram] = []
    group: dict[int, ChannelHistogram] = {}
    seen: set[int] = set()
    incomplete, limit = 0, max(2 * n, 10)
    for frame in frames:
        if frame.boot_counter != boot_counter:
            raise DeviceError(f"device boot counter changed {boot_counter} → "
                              f"{frame.boot_counter}: the sensor restarted mid-sweep",
                              "check the USB cable and power, then rerun with --resume")
        if frame.channel not in wanted:
            continue
        if frame.channel == wanted[0]:
            sync.add(frame.t_end_us, frame.host_time_s)
        seen.add(frame.channel)
        if group and (frame.sequence != next(iter(group.values())).sequence
                      or frame.channel in group):
            incomplete += 1  # a histogram of that measurement was lost, or is never sent
            if incomplete > limit:
                missing = sorted(set(wanted) - seen) or sorted(set(wanted) - set(group))
                raise DeviceError(f"the sensor sent {incomplete} measurements without channel "
                                  f"{', '.join(map(str, missing))}",
                                  "check [sensor].channel_mask (it must select every recorded "
                                  "channel) and the USB link, then --resume")
            group = {}
        group[frame.channel] = frame
        if len(group) < len(wanted):
            continue
        if len(sync) and sync.to_host(frame.t_start_us) >= not_before:
            got.extend(group[c] for c in wanted)
            if len(got) == n * len(wanted):
                return got
        group = {}
    raise DeviceError("the sensor stopped sending frames", "check the device, then --resume")


def check_held(robot: Robot, q_ref: Sequence[float], tol: float, what: str) -> None:
    """Raise :class:`RobotError` unless the robot is still ready and at ``q_ref`` (± ``tol`` rad).

    Run after a capture: frames taken while a protective stop hit, or while someone pushed
    or jogged the arm, must not be stored. ``robot.check_ready()`` is used when the backend
    has one (the UR: stops, robot mode, control script).
    """
    check_ready = getattr(robot, "check_ready", None)
    if check_ready is not None:
        check_ready()
    drift = float(np.max(np.abs(np.asarray(robot.joint_state().q) - np.asarray(q_ref))))
    if drift > tol:
        raise RobotError(f"{what}: the robot moved {drift:.4f} rad while its frames were "
                         f"captured (tolerance {tol}); its frames were discarded",
                         "check for a protective stop, a collision or someone jogging the "
                         "arm, then rerun (--resume for a sweep)")


def run_sweep(plan: SweepPlan, robot: Robot, sensor: Sensor, store, clock: Clock,
              progress: bool = True, on_pose: Callable[[int], None] | None = None,
              latency_s: float = 0.0, total: int | None = None) -> int:
    """Visit every pose of ``plan`` not yet in ``store`` and store its frames.

    The plan is checked against the envelope (including the robot's current position) before
    any motion. ``latency_s`` is the fixed delay from a frame's ``t_end_us`` to its reception
    (see :class:`ClockSync`) of the lowest recorded channel; it keeps frames that started
    before settling from passing as settled. ``total`` is the progress bar's whole (default: the
    grid's poses; an adaptive sweep passes its budget). The store must record the settings'
    channels. Returns the number of poses captured in this run.
    """
    from tqdm import tqdm

    s = plan.settings
    done = store.completed()
    todo = [i for i in plan.order if i not in done]
    check_plan(plan, robot.joint_state().q)
    stored = tuple(getattr(store, "channels", ()) or ())
    if stored and stored != s.recorded:
        raise ConfigError(f"the store records channels {list(stored)}, the sweep settings "
                          f"{list(s.recorded)}", "sweep with the store's channels")
    if not todo:
        return 0
    boot = int(store.meta["boot_counter"])
    info = sensor.hello()
    if info.boot_counter != boot:
        store.set_meta("boot_counters_seen",
                       sorted(set(store.meta.get("boot_counters_seen", [boot]))
                              | {info.boot_counter}))
        boot = info.boot_counter
    frames = iter(sensor.histograms())
    sync = ClockSync(latency_s=latency_s)
    bar = tqdm(total=total or plan.grid.n_poses, initial=len(done), unit="pose", disable=not progress,
               desc="sweep", dynamic_ncols=True)
    captured = 0
    try:
        for i in todo:
            q = plan.grid.q_of(i)
            plan.envelope.check(q, f"pose {i}")  # belt and braces; check_plan covered it
            robot.move_to(q, s.speed, s.accel)
            clock.sleep(s.settle_s)
            settled = clock.now()
            q_actual = np.asarray(robot.joint_state().q, dtype=np.float64)
            err = float(np.max(np.abs(q_actual - q)))
            if err > s.position_tol:
                raise RobotError(f"pose {i}: robot is {err:.4f} rad from its target after "
                                 f"settling (tolerance {s.position_tol})",
                                 "check for a protective stop or obstruction, then --resume")
            got = capture_frames(frames, s.n_frames, s.recorded, settled, sync, boot)
            # A protective / emergency stop or a push during the capture: discard this pose.
            check_held(robot, q_actual, s.position_tol, f"pose {i}")
            store.add_pose(i, q, q_actual, got, clock.now())
            captured += 1
            bar.update(1)
            if on_pose is not None:
                on_pose(i)
    except KeyboardInterrupt as exc:
        try:
            robot.stop()  # Ctrl-C between moves: make sure nothing keeps moving
        except RobotError as stop_exc:  # keep the Ctrl-C; say that stopping failed
            exc.add_note(f"stopping the robot failed: {stop_exc.message}")
        raise
    finally:
        bar.close()
    return captured
