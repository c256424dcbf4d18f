# SPDX-License-Identifier: MIT
"""UR5 (any UR CB3 / e-Series) backend over ur_rtde.

Motion uses ``RTDEControlInterface.moveJ(q, speed, acceleration)``; joint states come from
``RTDEReceiveInterface.getActualQ()`` with the controller's ``getTimestamp()``, mapped to the
host clock with a :class:`~tofprox.timesync.ClockSync` (lower envelope of (controller time,
host poll time) pairs), so a sample's time is when the controller measured it, not when we
happened to poll.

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

import socket
import struct
import threading
import time
from typing import Any, Callable, Sequence

import numpy as np

from tofprox.errors import RobotError
from tofprox.interfaces import JointState
from tofprox.timesync import ClockSync

__all__ = ["URRobot", "RTDE_PORT", "call_with_deadline", "probe_port", "probe_rtde"]

#: The RTDE port of the UR controller.
RTDE_PORT = 30004
#: Secondary-client (script) port the control interface uploads its script to.
SCRIPT_PORT = 30002
#: RTDE package type REQUEST_PROTOCOL_VERSION ('V').
_RTDE_REQUEST_PROTOCOL_VERSION = 86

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

    RTDE packages are ``uint16 size (big endian, incl. header), uint8 type, payload``. Raises
    :class:`RobotError` if the port refuses, or accepts but does not answer in ``timeout_s``.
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
            reply = b""
            while len(reply) < 3:
                sock.settimeout(max(0.01, deadline - time.monotonic()))
                chunk = sock.recv(64)
                if not chunk:
                    raise RobotError(f"{host}:{port} closed the connection during the RTDE "
                                     "handshake", _HINT_NET)
                reply += chunk
        except socket.timeout as exc:
            raise RobotError(f"{host}:{port} accepted the connection but did not answer the "
                             f"RTDE handshake within {timeout_s:.1f} s",
                             "is this really a UR controller? Power-cycle the controller or "
                             "check for a stale process holding RTDE") from exc
        except OSError as exc:
            raise RobotError(f"RTDE handshake with {host}:{port} failed ({exc})",
                             _HINT_NET) from exc
    size, kind = struct.unpack(">HB", reply[:3])
    if kind != _RTDE_REQUEST_PROTOCOL_VERSION:
        raise RobotError(f"{host}:{port} answered the RTDE handshake with package type {kind} "
                         f"(size {size}), expected {_RTDE_REQUEST_PROTOCOL_VERSION}",
                         "check that the address is a UR controller")


def call_with_deadline(fn: Callable[[], Any], timeout_s: float, what: str) -> Any:
    """Run ``fn()`` in a daemon thread; return its result or raise :class:`RobotError`.

    On timeout the thread is left running (a hung ur_rtde constructor cannot be interrupted);
    an exception raised by ``fn`` is re-raised as :class:`RobotError`.
    """
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["value"] = fn()
        except Exception as exc:  # noqa: BLE001 - ur_rtde raises bare RuntimeError
            box["error"] = exc

    thread = threading.Thread(target=work, name=f"tofprox-{what}", daemon=True)
    thread.start()
    thread.join(timeout_s)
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
        self._ctrl_lock = threading.Lock()  # a blocking moveJ must not stall joint_state()
        self.connect()

    # -- connection ------------------------------------------------------------------------
    def connect(self) -> None:
        """(Re)connect both interfaces, each under the deadline."""
        if self._probe:
            probe_rtde(self.host, self._rtde_port, self.connect_timeout_s)
            if self._want_control:
                probe_port(self.host, SCRIPT_PORT, self.connect_timeout_s)
        self._recv = call_with_deadline(lambda: self._receive_factory(self.host),
                                        self.connect_timeout_s,
                                        f"RTDEReceiveInterface({self.host!r})")
        if self._want_control:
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

    def close(self) -> None:
        """Disconnect (best effort on each interface)."""
        for iface in (self._ctrl, self._recv):
            if iface is not None:
                iface.disconnect()
        self._ctrl = self._recv = None

    # -- Robot interface ---------------------------------------------------------------------
    def joint_state(self) -> JointState:
        """The controller's latest actual joint angles, stamped with host time of measurement."""
        with self._lock:
            self._ensure_connected()
            q = np.asarray(self._recv.getActualQ(), dtype=np.float64)
            ts = float(self._recv.getTimestamp())
            now = time.monotonic()
            if q.shape != (6,):
                raise RobotError(f"RTDE returned {q.shape} joint angles, expected 6")
            if self._last_ts is not None and ts == self._last_ts and self._last_state is not None:
                return self._last_state
            self._sync.add(int(round(ts * 1e6)), now)
            self._last_ts = ts
            self._last_state = JointState(t=float(self._sync.to_host(int(round(ts * 1e6)))), q=q)
            return self._last_state

    def move_to(self, q: Sequence[float], speed: float, accel: float) -> None:
        """Guarded, blocking moveJ to ``q`` (rad) at ``speed`` rad/s, ``accel`` rad/s²."""
        target = [float(x) for x in q]
        if len(target) != 6 or not np.all(np.isfinite(target)):
            raise RobotError(f"joint target {q!r} must be 6 finite angles in rad")
        if self.envelope is not None:
            e = self.envelope
            e.check(target, "moveJ target")
            if not (0 < speed <= e.max_speed and 0 < accel <= e.max_accel):
                raise RobotError(f"speed {speed} rad/s / accel {accel} rad/s² exceed the "
                                 f"envelope caps {e.max_speed} / {e.max_accel}",
                                 "lower them in the config")
            e.check(self.joint_state().q, "the robot's current position")
        if not self._want_control:
            raise RobotError("this UR connection was opened without the control interface")
        with self._lock:
            self._ensure_connected()
        with self._ctrl_lock:
            try:
                ok = self._ctrl.moveJ(target, float(speed), float(accel))
            except RuntimeError as exc:
                raise RobotError(f"moveJ failed: {exc}", _HINT_NET) from exc
        if not ok:
            raise RobotError(f"moveJ to {np.round(target, 4).tolist()} was rejected or "
                             f"interrupted ({self._status()})",
                             "clear the protective/emergency stop on the teach pendant, make "
                             "sure the robot is in Remote Control mode, then --resume")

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
        """Decelerate and stop any moveJ (stopJ at 2 rad/s²)."""
        if self._ctrl is not None:
            self._ctrl.stopJ(2.0)
