# SPDX-License-Identifier: MIT
"""UR5 (any UR CB3 / e-Series) backend over ur_rtde.

Motion uses ``RTDEControlInterface.moveJ(q, speed, acceleration, asynchronous=True)`` (rad,
rad/s and rad/s² of the leading axis; linear in joint space) and waits for arrival by polling
the receive interface, so Ctrl-C, a timeout or a lost link can end in ``stopJ(2.0)``. Before
anything is sent: target and current position inside the envelope, speed/accel under the
envelope caps and ur_rtde's own limits (3.14 rad/s, 40 rad/s²), and :meth:`URRobot.check_ready`
(robot mode RUNNING, no protective / emergency stop, control script running). ur_rtde reports
a protective / emergency stop by moveJ returning False, not by raising.

Joint states come from ``RTDEReceiveInterface.getActualQ()`` with ``getTimestamp()`` (s since
the controller started) of the same sample, mapped to the host's monotonic clock (the one
frames are stamped with) by a :class:`~tofprox.timesync.ClockSync` over (controller time,
host poll time) pairs: its lower envelope removes polling jitter, so a sample's time is when
the controller measured it (plus the unobservable minimum network delay, well under 1 ms).

The ur_rtde constructors have no timeout of their own: against a port that accepts but never
answers they hang forever, and against dropped SYNs they take ≈134 s. Worse, measured here with
ur-rtde 1.6.5: a hanging constructor **holds the GIL**, so a worker-thread deadline alone
cannot fire (the whole process freezes). We therefore first run our own RTDE handshake with
socket timeouts (:func:`probe_rtde`: REQUEST_PROTOCOL_VERSION, which the controller answers at
once) and, for the control interface, check that the script and dashboard ports accept; only
then construct each interface, still inside a daemon worker thread with a deadline (which
covers constructors that block while releasing the GIL, and injected test doubles).
"""

from __future__ import annotations

import faulthandler
import socket
import struct
import threading
import time
from typing import Any, Callable, Sequence

import numpy as np

from tofprox.errors import RobotError
from tofprox.interfaces import JointState
from tofprox.timesync import ClockSync

__all__ = ["URRobot", "RTDE_PORT", "UR_JOINT_SPEED_MAX", "UR_JOINT_ACCEL_MAX", "call_with_deadline",
           "probe_port", "probe_rtde"]

#: The RTDE port of the UR controller.
RTDE_PORT = 30004
#: Secondary-client (script) port the control interface uploads its script to.
SCRIPT_PORT = 30002
#: RTDE package type REQUEST_PROTOCOL_VERSION ('V').
_RTDE_REQUEST_PROTOCOL_VERSION = 86
#: ur_rtde's own moveJ limits (``UR_JOINT_VELOCITY_MAX`` / ``UR_JOINT_ACCELERATION_MAX`` in
#: rtde_control_interface.h): beyond them moveJ throws (std::range_error → ValueError).
UR_JOINT_SPEED_MAX = 3.14  # rad/s
UR_JOINT_ACCEL_MAX = 40.0  # rad/s²
#: A move has arrived when every joint is this close to its target (rad) ...
_REACHED_TOL_RAD = 2e-3
#: ... and slower than this (rad/s).
_AT_REST_RAD_S = 0.01
#: Poll period while waiting for a move, s (one 125 Hz RTDE sample).
_POLL_S = 0.008
#: ``getRobotMode()`` value ROBOT_MODE_RUNNING (power on, brakes released).
_ROBOT_MODE_RUNNING = 7
_ROBOT_MODES = {-1: "no controller", 0: "disconnected", 1: "confirm safety", 2: "booting",
                3: "power off", 4: "power on", 5: "idle", 6: "backdrive", 7: "running",
                8: "updating firmware"}

_HINT_NET = ("check that the robot is powered on, its IP is right and reachable (ping it), "
             "and that no other program holds the RTDE connection")


def probe_port(host: str, port: int, timeout_s: float) -> None:
    """Raise :class:`RobotError` unless a TCP connection to ``host:port`` opens in time."""
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as exc:
        raise RobotError(f"cannot reach the UR controller at {host}:{port} ({exc})",
                         _HINT_NET) from exc


def probe_rtde(host: str, port: int = RTDE_PORT, timeout_s: float = 5.0) -> None:
    """Check that an RTDE server answers: send REQUEST_PROTOCOL_VERSION (v2), await the reply.

    RTDE packages are ``uint16 size (big endian, incl. the 3-byte header), uint8 type,
    payload``; the request carries ``uint16 version``, the reply ``uint8 accepted``. Packages
    of other types arriving first (e.g. TEXT_MESSAGE 'M') are skipped, as UR's own client
    does. Raises :class:`RobotError` if the port refuses, or accepts but does not answer in
    ``timeout_s``, or answers with something that is not RTDE.
    """
    deadline = time.monotonic() + timeout_s
    try:
        sock = socket.create_connection((host, port), timeout=timeout_s)
    except OSError as exc:
        raise RobotError(f"cannot reach the UR controller's RTDE port {host}:{port} ({exc})",
                         _HINT_NET) from exc
    with sock:
        try:
            sock.sendall(struct.pack(">HBH", 5, _RTDE_REQUEST_PROTOCOL_VERSION, 2))
            buf = b""
            while True:
                while len(buf) >= 3:
                    size, kind = struct.unpack(">HB", buf[:3])
                    if size < 3:
                        raise RobotError(f"{host}:{port} sent an invalid RTDE package (size "
                                         f"{size})", "check that the address is a UR controller")
                    if kind == _RTDE_REQUEST_PROTOCOL_VERSION:
                        return
                    if len(buf) < size:
                        break
                    buf = buf[size:]  # another package type: skip it whole
                sock.settimeout(max(0.01, deadline - time.monotonic()))
                chunk = sock.recv(256)
                if not chunk:
                    raise RobotError(f"{host}:{port} closed the connection during the RTDE "
                                     "handshake", _HINT_NET)
                buf += chunk
                if time.monotonic() > deadline:
                    raise socket.timeout("deadline")
        except socket.timeout as exc:
            raise RobotError(f"{host}:{port} accepted the connection but did not answer the "
                             f"RTDE handshake within {timeout_s:.1f} s",
                             "is this really a UR controller? Power-cycle the controller or "
                             "check for a stale process holding RTDE") from exc
        except OSError as exc:
            raise RobotError(f"RTDE handshake with {host}:{port} failed ({exc})",
                             _HINT_NET) from exc


#: Extra time, s, after a deadline before the GIL watchdog ends a frozen process.
GIL_WATCHDOG_GRACE_S = 5.0


def call_with_deadline(fn: Callable[[], Any], timeout_s: float, what: str) -> Any:
    """Run ``fn()`` in a daemon thread; return its result or raise :class:`RobotError`.

    On timeout the thread is left running (a hung ur_rtde constructor cannot be interrupted);
    an exception raised by ``fn`` is re-raised as :class:`RobotError`.

    A constructor that hangs while *holding the GIL* (ur-rtde 1.6.5 does; e.g. the control
    interface waiting forever for its script to start) freezes every Python thread, so our
    deadline could never fire and Ctrl-C would do nothing. For that case a
    :func:`faulthandler.dump_traceback_later` watchdog (a C thread that needs no GIL) is armed
    for ``timeout_s + GIL_WATCHDOG_GRACE_S``: it prints the stack (naming the hung ur_rtde
    call) and exits the process with status 1. Nothing is lost: the sweep store commits per
    pose. It is disarmed as soon as we regain control.
    """
    box: dict[str, Any] = {}

    def ur_rtde_call_hung_holding_the_gil__check_remote_control_and_pendant() -> None:
        try:
            box["value"] = fn()
        except Exception as exc:  # noqa: BLE001 - ur_rtde raises bare RuntimeError
            box["error"] = exc

    thread = threading.Thread(
        target=ur_rtde_call_hung_holding_the_gil__check_remote_control_and_pendant,
        name=f"tofprox-{what}", daemon=True)
    faulthandler.dump_traceback_later(timeout_s + GIL_WATCHDOG_GRACE_S, exit=True)
    try:
        thread.start()
        thread.join(timeout_s)
    finally:
        faulthandler.cancel_dump_traceback_later()
    if thread.is_alive():
        raise RobotError(f"{what} did not return within {timeout_s:.1f} s (the controller "
                         "accepted the connection but never answered)",
                         "make sure the robot is in Remote Control mode with no other RTDE "
                         "client connected, then retry")
    if "error" in box:
        raise RobotError(f"{what} failed: {box['error']}", _HINT_NET) from box["error"]
    return box["value"]


def _default_factories() -> tuple[Callable[[str], Any], Callable[[str], Any]]:
    try:
        import rtde_control
        import rtde_receive
    except ImportError as exc:
        raise RobotError("the ur_rtde package is not installed",
                         "pip install 'tofprox[robot]' (ur-rtde)") from exc
    return rtde_control.RTDEControlInterface, rtde_receive.RTDEReceiveInterface


class URRobot:
    """A UR arm through ur_rtde, implementing :class:`tofprox.interfaces.Robot`.

    Parameters
    ----------
    host:
        Controller hostname or IP.
    envelope:
        Optional :class:`tofprox.sweep.Envelope`; every target and the current position are
        checked against it before moving, and speed/accel against its caps.
    connect_timeout_s:
        Deadline for probing and for each interface constructor, s.
    control_factory, receive_factory:
        Callables ``(host) -> interface``; default ``rtde_control.RTDEControlInterface`` and
        ``rtde_receive.RTDEReceiveInterface``. Tests inject doubles here.
    probe:
        Run :func:`probe_rtde` (and probe the script port) before constructing; disable only
        for injected doubles.
    rtde_port:
        RTDE port probed (tests point it at a fake server).
    control:
        Connect the control interface too (``live`` only needs receive).
    """

    def __init__(self, host: str, envelope=None, connect_timeout_s: float = 5.0,
                 control_factory: Callable[[str], Any] | None = None,
                 receive_factory: Callable[[str], Any] | None = None,
                 probe: bool = True, control: bool = True, rtde_port: int = RTDE_PORT) -> None:
        if control_factory is None or receive_factory is None:
            dc, dr = _default_factories()
            control_factory = control_factory or dc
            receive_factory = receive_factory or dr
        self.host = host
        self.envelope = envelope
        self.connect_timeout_s = connect_timeout_s
        self._control_factory = control_factory
        self._receive_factory = receive_factory
        self._probe = probe
        self._rtde_port = rtde_port
        self._want_control = control
        self._ctrl: Any = None
        self._recv: Any = None
        self._sync = ClockSync(window=2000, min_span_s=5.0, max_drift=1e-3)
        self._last_ts: float | None = None
        self._last_state: JointState | None = None
        self._lock = threading.Lock()  # receive side and (re)connection
        self._ctrl_lock = threading.Lock()  # one motion at a time; joint_state() stays free
        self.connect()

    # -- connection ------------------------------------------------------------------------
    def connect(self) -> None:
        """(Re)connect both interfaces, each under the deadline.

        Stale interfaces are disconnected first: a second control interface alive next to an old
        one would fight it over the control script. Before the control interface is built (it
        uploads and waits, without a timeout, for its script to run), the receive side must
        report the arm powered, brakes released and not stopped (:meth:`check_ready`).
        Connecting never moves the robot.
        """
        self._drop_interfaces()
        self._last_ts = self._last_state = None
        if self._probe:
            probe_rtde(self.host, self._rtde_port, self.connect_timeout_s)
            if self._want_control:
                probe_port(self.host, SCRIPT_PORT, self.connect_timeout_s)
        self._recv = call_with_deadline(lambda: self._receive_factory(self.host),
                                        self.connect_timeout_s,
                                        f"RTDEReceiveInterface({self.host!r})")
        if self._want_control:
            self._check_receive_ready()
            self._ctrl = call_with_deadline(lambda: self._control_factory(self.host),
                                            self.connect_timeout_s,
                                            f"RTDEControlInterface({self.host!r})")

    def _ensure_connected(self) -> None:
        ok = self._recv is not None and self._recv.isConnected()
        if self._want_control:
            ok = ok and self._ctrl is not None and self._ctrl.isConnected()
        if ok:
            return
        try:
            self.connect()
        except RobotError as exc:
            raise RobotError(f"lost the connection to the UR controller at {self.host} and "
                             f"could not reconnect: {exc.message}", exc.hint) from exc

    def _drop_interfaces(self) -> None:
        """Disconnect and forget both interfaces (a lost one may raise; it is gone either way)."""
        ctrl, recv, self._ctrl, self._recv = self._ctrl, self._recv, None, None
        for iface in (ctrl, recv):
            if iface is not None:
                try:
                    iface.disconnect()
                except RuntimeError:
                    pass  # already disconnected: ur_rtde raises when the socket is gone

    def close(self) -> None:
        """Disconnect both interfaces."""
        self._drop_interfaces()

    def _check_receive_ready(self) -> None:
        """Raise :class:`RobotError` unless the arm can move: running, no protective/e-stop."""
        r = self._recv
        try:
            mode = int(r.getRobotMode())
            protective, emergency = bool(r.isProtectiveStopped()), bool(r.isEmergencyStopped())
            safety = int(r.getSafetyMode())
        except RuntimeError as exc:
            raise RobotError(f"cannot read the robot's state from {self.host}: {exc}",
                             _HINT_NET) from exc
        if emergency:
            raise RobotError(f"the UR at {self.host} is EMERGENCY STOPPED (safety mode {safety})",
                             "release the emergency stop, reset it on the teach pendant, then "
                             "retry (with --resume for a sweep)")
        if protective:
            raise RobotError(f"the UR at {self.host} is in PROTECTIVE STOP (safety mode "
                             f"{safety})", "find the cause, unlock the protective stop on the "
                             "teach pendant, then retry (with --resume for a sweep)")
        if mode != _ROBOT_MODE_RUNNING:
            raise RobotError(f"the UR at {self.host} is not ready to move (robot mode {mode} = "
                             f"{_ROBOT_MODES.get(mode, 'unknown')})",
                             "power the arm on and release the brakes on the teach pendant, "
                             "then retry")

    def check_ready(self) -> None:
        """Raise :class:`RobotError` unless a motion command would be executed right now.

        Checks the connection, the robot mode, protective / emergency stop and that the
        ur_rtde control script runs (a protective stop aborts it while the RTDE socket stays
        connected). Called before every move and by the sweep after every pose's capture.
        """
        with self._lock:
            self._ensure_connected()
            self._check_receive_ready()
            if self._want_control:
                try:
                    running = bool(self._ctrl.isProgramRunning())
                except RuntimeError as exc:
                    raise RobotError(f"cannot read the program state of {self.host}: {exc}",
                                     _HINT_NET) from exc
                if not running:
                    raise RobotError(f"the ur_rtde control script is not running on {self.host} "
                                     "(stopped from the pendant, or aborted by a protective "
                                     "stop)", "make sure the robot is in Remote Control mode "
                                     "and rerun the command (with --resume for a sweep); it "
                                     "uploads the script again")

    # -- Robot interface ---------------------------------------------------------------------
    def joint_state(self) -> JointState:
        """The controller's latest actual joint angles, stamped with host time of measurement."""
        with self._lock:
            self._ensure_connected()
            q, ts, now = self._read_sample()
            if q.shape != (6,):
                raise RobotError(f"RTDE returned {q.shape} joint angles, expected 6")
            if self._last_ts is not None and ts == self._last_ts and self._last_state is not None:
                return self._last_state
            self._sync.add(int(round(ts * 1e6)), now)
            self._last_ts = ts
            self._last_state = JointState(t=float(self._sync.to_host(int(round(ts * 1e6)))), q=q)
            return self._last_state

    def _read_sample(self) -> tuple[np.ndarray, float, float]:
        """(q, controller timestamp s, host time s) of ONE RTDE sample.

        ur_rtde's receive thread replaces its state between our two getter calls now and
        then; reading the timestamp before and after ``getActualQ`` and retrying when it
        changed keeps q and its timestamp from different samples (8 ms apart at 125 Hz).
        """
        r = self._recv
        for _ in range(5):
            ts = float(r.getTimestamp())
            q = np.asarray(r.getActualQ(), dtype=np.float64)
            now = time.monotonic()
            if float(r.getTimestamp()) == ts:
                return q, ts, now
        raise RobotError(f"RTDE samples from {self.host} changed under every read (5 tries)",
                         "the receive interface is misbehaving; reconnect and retry")

    def move_to(self, q: Sequence[float], speed: float, accel: float) -> None:
        """Guarded moveJ to ``q`` (rad) at ``speed`` rad/s, ``accel`` rad/s²; returns on arrival.

        Everything is checked before the command is sent: target and current position inside
        the envelope, speed / accel under the caps, robot ready (:meth:`check_ready`). The
        move is sent asynchronously and awaited here, so a Ctrl-C, a timeout or a lost
        connection ends in ``stopJ``; a protective / emergency stop raises
        :class:`RobotError`.
        """
        target = [float(x) for x in q]
        if len(target) != 6 or not np.all(np.isfinite(target)):
            raise RobotError(f"joint target {q!r} must be 6 finite angles in rad")
        if self.envelope is None:
            raise RobotError("refusing to move the UR without an envelope (joint box and "
                             "speed / acceleration caps)", "pass envelope= (the commands take "
                             "it from [envelope] in the config)")
        if not self._want_control:
            raise RobotError("this UR connection was opened without the control interface")
        e = self.envelope
        e.check(target, "moveJ target")
        speed, accel = float(speed), float(accel)
        cap_v, cap_a = min(e.max_speed, UR_JOINT_SPEED_MAX), min(e.max_accel, UR_JOINT_ACCEL_MAX)
        if not (0 < speed <= cap_v and 0 < accel <= cap_a):
            raise RobotError(f"speed {speed} rad/s / accel {accel} rad/s² exceed the caps "
                             f"{cap_v} / {cap_a} (envelope, and ur_rtde's own limits)",
                             "lower them in the config")
        self.check_ready()  # may reconnect; connecting never moves the arm
        # moveJ is linear in joint space, so a box envelope holding both ends holds the path.
        start_q = self.joint_state().q
        e.check(start_q, "the robot's current position")
        with self._ctrl_lock:
            try:
                # Asynchronous: a blocking moveJ cannot be interrupted (Ctrl-C waits for the
                # C++ call, and ur_rtde's script runs a blocking movej inline, so stopJ is
                # not even read until it ends). We wait here instead, where we can stopJ.
                ok = self._ctrl.moveJ(target, speed, accel, True)
            except (RuntimeError, ValueError) as exc:
                raise RobotError(f"moveJ failed: {exc}", _HINT_NET) from exc
            if not ok:
                # ur_rtde returns False on a protective / emergency stop or a stopped
                # control script; it does not raise.
                raise RobotError(f"moveJ to {np.round(target, 4).tolist()} was rejected "
                                 f"({self._status()})",
                                 "clear the protective/emergency stop on the teach pendant, "
                                 "make sure the robot is in Remote Control mode, then --resume")
            try:
                self._wait_until_reached(np.asarray(target), start_q, speed, accel)
            except BaseException as exc:
                try:
                    self.stop()  # Ctrl-C, timeout or lost connection: do not let the arm coast
                except RobotError as stop_exc:
                    exc.add_note(f"and stopping the arm failed too: {stop_exc.message}")
                raise

    def _wait_until_reached(self, target: np.ndarray, start_q: np.ndarray, speed: float,
                            accel: float) -> None:
        """Poll RTDE receive until the arm rests at ``target``; raise on a stop or timeout."""
        from tofprox.sweep import move_time

        expected = move_time(float(np.max(np.abs(target - start_q))), speed, accel)
        limit_s = 1.5 * expected + 5.0
        deadline = time.monotonic() + limit_s
        while True:
            with self._lock:
                r = self._recv
                try:
                    stopped = bool(r.isProtectiveStopped()) or bool(r.isEmergencyStopped())
                    q = np.asarray(r.getActualQ(), dtype=np.float64)
                    qd = np.asarray(r.getActualQd(), dtype=np.float64)
                except RuntimeError as exc:
                    raise RobotError(f"lost the UR at {self.host} during a move: {exc}",
                                     _HINT_NET) from exc
            if stopped:
                raise RobotError(f"moveJ to {np.round(target, 4).tolist()} was interrupted "
                                 f"({self._status()})",
                                 "clear the protective/emergency stop on the teach pendant, "
                                 "make sure the robot is in Remote Control mode, then --resume")
            if (float(np.max(np.abs(q - target))) <= _REACHED_TOL_RAD
                    and float(np.max(np.abs(qd))) <= _AT_REST_RAD_S):
                return
            if time.monotonic() > deadline:
                raise RobotError(f"moveJ to {np.round(target, 4).tolist()} did not arrive "
                                 f"within {limit_s:.0f} s (now {np.round(q, 4).tolist()}); the arm was stopped",
                                 "check the pendant for a paused program or reduced mode, "
                                 "then --resume")
            time.sleep(_POLL_S)

    def _status(self) -> str:
        try:
            parts = [f"safety mode {self._recv.getSafetyMode()}"]
            if self._recv.isProtectiveStopped():
                parts.append("PROTECTIVE STOP")
            if self._recv.isEmergencyStopped():
                parts.append("EMERGENCY STOP")
            return ", ".join(parts)
        except RuntimeError as exc:
            return f"status unavailable: {exc}"

    def stop(self) -> None:
        """Decelerate and stop any moveJ: ``stopJ(a)`` with a = 2 rad/s² (leading axis)."""
        if self._ctrl is None:
            return
        try:
            self._ctrl.stopJ(2.0)
        except RuntimeError as exc:
            raise RobotError(f"stopJ failed: {exc}", "stop the arm from the teach pendant "
                             "(or its emergency stop)") from exc
