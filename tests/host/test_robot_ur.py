# SPDX-License-Identifier: MIT
"""URRobot against test doubles at the ur_rtde boundary, and the probe against fake servers."""

import math
import socket
import struct
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

from tofprox.errors import RobotError
from tofprox.robot.ur import URRobot, call_with_deadline, probe_rtde
from tofprox.sweep import Envelope

ENV = Envelope(q_min=(-math.pi,) * 6, q_max=(math.pi,) * 6, max_speed=1.0, max_accel=1.0)


class FakeArm:
    """Shared state of the fake controller: joint angles and a controller clock."""

    def __init__(self):
        self.q = [0.0, -1.5, 0.0, -1.5, 0.0, 0.0]
        self.ts = 100.0
        self.connected = True
        self.protective_stop = False
        self.emergency_stop = False
        self.robot_mode = 7  # ROBOT_MODE_RUNNING
        self.program_running = True
        self.moves = []
        self.events = []  # constructor / disconnect order
        self.stop_during_move = False  # a protective stop hits while moving
        self.stall = False  # an accepted move never arrives
        self.asynchronous = []


class FakeReceive:
    def __init__(self, arm, host):
        self.arm = arm
        self.host = host

    def getActualQ(self):
        return list(self.arm.q)

    def getActualQd(self):
        return [0.0] * 6

    def getTimestamp(self):
        return self.arm.ts

    def isConnected(self):
        # Checked once per joint_state(): let a new 125 Hz sample arrive between polls.
        self.arm.ts += 0.008
        return self.arm.connected

    def getSafetyMode(self):
        return 3 if self.arm.protective_stop else 1

    def isProtectiveStopped(self):
        return self.arm.protective_stop

    def isEmergencyStopped(self):
        return self.arm.emergency_stop

    def getRobotMode(self):
        return self.arm.robot_mode

    def disconnect(self):
        self.arm.events.append("recv.disconnect")


class FakeControl:
    """Behaves like ur_rtde's moveJ: False (no exception) on a protective stop or dead script,
    std::range_error (ValueError) beyond 3.14 rad/s or 40 rad/s²."""

    def __init__(self, arm, host):
        self.arm = arm

    def moveJ(self, q, speed=1.05, acceleration=1.4, asynchronous=False):
        if not (0 <= speed <= 3.14 and 0 <= acceleration <= 40.0):
            raise ValueError("The value is not within [0;3.14]")
        if self.arm.protective_stop or not self.arm.program_running:
            return False
        self.arm.moves.append((list(q), speed, acceleration))
        self.arm.asynchronous.append(asynchronous)
        if self.arm.stop_during_move:  # accepted, then stopped halfway
            self.arm.q = [a + 0.5 * (b - a) for a, b in zip(self.arm.q, q)]
            self.arm.protective_stop, self.arm.program_running = True, False
            return True
        if self.arm.stall:  # accepted, never arrives (until stopJ)
            return True
        self.arm.q = list(q)
        return True

    def isProgramRunning(self):
        return self.arm.program_running

    def isConnected(self):
        return self.arm.connected

    def stopJ(self, a=2.0, asynchronous=False):
        self.arm.moves.append(("stop", a))

    def disconnect(self):
        self.arm.events.append("ctrl.disconnect")


def make(arm, **kw):
    counts = {"recv": 0, "ctrl": 0}

    def recv(host):
        counts["recv"] += 1
        arm.events.append("recv.new")
        arm.connected = True
        return FakeReceive(arm, host)

    def ctrl(host):
        counts["ctrl"] += 1
        arm.events.append("ctrl.new")
        return FakeControl(arm, host)

    robot = URRobot("10.0.0.2", envelope=ENV, control_factory=ctrl, receive_factory=recv,
                    probe=False, connect_timeout_s=1.0, **kw)
    return robot, counts


def test_move_and_joint_state_through_ur_rtde_calls():
    arm = FakeArm()
    robot, _ = make(arm)
    target = [0.1, -1.4, 0.2, -1.0, 0.5, 0.3]
    robot.move_to(target, 0.5, 0.4)
    assert arm.moves == [(target, 0.5, 0.4)]
    assert arm.asynchronous == [True]  # sent async, awaited by polling (so it can be stopped)
    s1 = robot.joint_state()
    s2 = robot.joint_state()
    np.testing.assert_allclose(s1.q, target)
    assert s2.t > s1.t  # controller timestamps, mapped to host time
    robot.stop()
    assert arm.moves[-1] == ("stop", 2.0)


def test_envelope_refuses_before_any_motion():
    arm = FakeArm()
    robot, _ = make(arm)
    with pytest.raises(RobotError, match="outside the envelope"):
        robot.move_to([4.0, 0, 0, 0, 0, 0], 0.5, 0.5)
    with pytest.raises(RobotError, match="caps"):
        robot.move_to([0.0] * 6, 3.0, 0.5)
    arm.q = [0.0, 0.0, 0.0, 0.0, 0.0, 3.5]  # robot currently outside the box
    with pytest.raises(RobotError, match="current position"):
        robot.move_to([0.0] * 6, 0.5, 0.5)
    assert arm.moves == []


def test_protective_stop_gives_clear_error():
    arm = FakeArm()
    robot, _ = make(arm)
    arm.protective_stop = True
    with pytest.raises(RobotError, match="PROTECTIVE STOP") as exc:
        robot.move_to([0.0] * 6, 0.5, 0.5)
    assert "teach pendant" in str(exc.value)
    assert arm.moves == []  # refused before moveJ was even sent


@pytest.mark.parametrize("state, match", [
    ({"emergency_stop": True}, "EMERGENCY STOPPED"),
    ({"robot_mode": 3}, "robot mode 3 = power off"),
    ({"program_running": False}, "control script is not running"),
])
def test_not_ready_is_refused_before_movej(state, match):
    arm = FakeArm()
    robot, _ = make(arm)
    for k, v in state.items():
        setattr(arm, k, v)
    with pytest.raises(RobotError, match=match):
        robot.move_to([0.0, -1.5, 0.0, -1.5, 0.0, 0.1], 0.5, 0.5)
    assert arm.moves == []


def test_protective_stop_during_movej_returns_false_and_is_reported():
    """ur_rtde's moveJ does not raise on a protective stop mid-move: it returns False."""
    arm = FakeArm()
    robot, _ = make(arm)
    arm.stop_during_move = True
    with pytest.raises(RobotError, match="interrupted.*PROTECTIVE STOP"):
        robot.move_to([0.0, -1.5, 0.0, -1.5, 0.0, 0.4], 0.5, 0.5)
    with pytest.raises(RobotError, match="PROTECTIVE STOP"):  # and nothing moves after it
        robot.move_to([0.0, -1.5, 0.0, -1.5, 0.0, 0.0], 0.5, 0.5)
    assert [m for m in arm.moves if m[0] != "stop"] == [([0.0, -1.5, 0.0, -1.5, 0.0, 0.4],
                                                           0.5, 0.5)]


def test_ctrl_c_while_moving_stops_the_arm():
    arm = FakeArm()
    robot, _ = make(arm)
    arm.stall = True
    polls = {"n": 0}
    real = FakeReceive.getActualQd

    def sigint_on_third_poll(self):
        polls["n"] += 1
        if polls["n"] == 3:
            raise KeyboardInterrupt
        return real(self)

    FakeReceive.getActualQd = sigint_on_third_poll
    try:
        with pytest.raises(KeyboardInterrupt):
            robot.move_to([0.0, -1.5, 0.0, -1.5, 0.0, 0.4], 0.5, 0.5)
    finally:
        FakeReceive.getActualQd = real
    assert arm.moves[-1] == ("stop", 2.0)


def test_move_that_never_arrives_times_out_and_stops(monkeypatch):
    import tofprox.robot.ur as ur

    arm = FakeArm()
    robot, _ = make(arm)
    arm.stall = True
    clock = {"t": 1000.0}

    def fake_monotonic():
        clock["t"] += 1.0  # every poll costs a simulated second
        return clock["t"]

    monkeypatch.setattr(ur.time, "monotonic", fake_monotonic)
    monkeypatch.setattr(ur.time, "sleep", lambda s: None)
    with pytest.raises(RobotError, match=r"did not arrive within \d+ s"):
        robot.move_to([0.0, -1.5, 0.0, -1.5, 0.0, 0.2], 0.5, 0.5)
    assert arm.moves[-1] == ("stop", 2.0)


def test_caps_include_ur_rtde_limits_and_motion_needs_an_envelope():
    arm = FakeArm()
    wide = Envelope(q_min=(-math.pi,) * 6, q_max=(math.pi,) * 6, max_speed=3.14, max_accel=40.0)
    robot, _ = make(arm)
    robot.envelope = wide
    with pytest.raises(RobotError, match="exceed the caps"):
        robot.move_to([0.0] * 6, math.pi, 1.0)  # π > 3.14: ur_rtde would throw ValueError
    with pytest.raises(Exception, match="max_speed"):
        Envelope(q_min=(-1.0,) * 6, q_max=(1.0,) * 6, max_speed=math.pi, max_accel=1.0)
    robot.envelope = None
    with pytest.raises(RobotError, match="without an envelope"):
        robot.move_to([0.0] * 6, 0.5, 0.5)
    assert arm.moves == []


def test_movej_value_error_is_a_robot_error():
    arm = FakeArm()
    robot, _ = make(arm)

    def range_error(q, speed, accel, asynchronous=False):
        raise ValueError("The value is not within [0;3.14]")

    robot._ctrl.moveJ = range_error
    with pytest.raises(RobotError, match="moveJ failed: The value is not within"):
        robot.move_to([0.0, -1.5, 0.0, -1.5, 0.0, 0.1], 0.5, 0.5)


def test_joint_state_never_pairs_q_with_another_samples_timestamp():
    """The receive thread may swap samples between getTimestamp and getActualQ."""
    arm = FakeArm()

    class Racy(FakeReceive):
        calls = 0

        def getTimestamp(self):
            return self.arm.ts

        def getActualQ(self):
            Racy.calls += 1
            q = list(self.arm.q)
            if Racy.calls % 2 == 1:  # a new sample lands right after every other read
                self.arm.ts += 0.008
                self.arm.q = [self.arm.ts] * 6
            return q

    robot = URRobot("10.0.0.2", envelope=ENV, control_factory=lambda h: FakeControl(arm, h),
                    receive_factory=lambda h: Racy(arm, h), probe=False, control=False)
    arm.q = [arm.ts] * 6
    for _ in range(6):
        # q encodes the controller time of its sample; the stamp must come from the same one.
        state = robot.joint_state()
        assert robot._last_ts == state.q[0]


def test_reconnect_disconnects_stale_interfaces_first():
    arm = FakeArm()
    robot, _ = make(arm)
    arm.events.clear()
    arm.connected = False
    robot.joint_state()
    assert arm.events == ["ctrl.disconnect", "recv.disconnect", "recv.new", "ctrl.new"]
    assert arm.moves == []  # reconnecting moved nothing


def test_control_interface_not_built_while_robot_is_not_ready():
    arm = FakeArm()
    arm.robot_mode = 5  # idle: brakes not released; the script upload would wait forever
    with pytest.raises(RobotError, match="not ready to move"):
        make(arm)
    assert "ctrl.new" not in arm.events


def test_reconnects_after_connection_loss():
    arm = FakeArm()
    robot, counts = make(arm)
    assert counts == {"recv": 1, "ctrl": 1}
    arm.connected = False
    robot.joint_state()
    assert counts == {"recv": 2, "ctrl": 2}


def test_reconnect_failure_is_clear():
    arm = FakeArm()
    robot, _ = make(arm)
    arm.connected = False

    def refuse(host):
        raise RuntimeError("Could not connect to robot at 10.0.0.2:30004, verify the IP")

    robot._receive_factory = refuse
    with pytest.raises(RobotError, match="could not reconnect.*verify the IP"):
        robot.joint_state()


def test_hanging_constructor_hits_our_deadline():
    release = threading.Event()

    def hang(host):
        release.wait(30)
        return FakeReceive(FakeArm(), host)

    t0 = time.monotonic()
    with pytest.raises(RobotError, match="did not return within 0.3 s"):
        URRobot("10.0.0.2", receive_factory=hang, control_factory=hang, probe=False,
                connect_timeout_s=0.3)
    assert time.monotonic() - t0 < 2.0
    release.set()


def test_constructor_hanging_with_the_gil_held_cannot_freeze_the_process():
    """A thread deadline cannot fire while a C call holds the GIL; the watchdog must."""
    code = textwrap.dedent("""
        import re, time
        import tofprox.robot.ur as ur
        ur.GIL_WATCHDOG_GRACE_S = 1.0
        hold_gil = lambda host: re.match(r"(a+)+$", "a" * 34 + "b")  # minutes, GIL held
        ur.URRobot("10.0.0.2", receive_factory=hold_gil, control_factory=hold_gil,
                   probe=False, connect_timeout_s=0.5)
        print("RETURNED")
    """)
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert time.monotonic() - t0 < 30
    assert proc.returncode != 0 and "RETURNED" not in proc.stdout
    assert "ur_rtde_call_hung_holding_the_gil" in proc.stderr, proc.stderr


def test_call_with_deadline_wraps_errors():
    with pytest.raises(RobotError, match="boom"):
        call_with_deadline(lambda: (_ for _ in ()).throw(RuntimeError("boom")), 1.0, "x")


def _server(answer: bool, preamble: bytes = b""):
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    conns = []

    def run():
        while True:
            try:
                c, _ = srv.accept()
            except OSError:
                return
            conns.append(c)
            if answer:
                data = c.recv(16)
                assert struct.unpack(">HBH", data[:5]) == (5, 86, 2)
                c.sendall(preamble + struct.pack(">HBB", 4, 86, 1))

    threading.Thread(target=run, daemon=True).start()
    return srv, conns


def test_probe_rtde_against_fake_servers():
    srv, _ = _server(answer=True)
    probe_rtde("127.0.0.1", srv.getsockname()[1], 2.0)
    srv.close()
    silent, _ = _server(answer=False)
    t0 = time.monotonic()
    with pytest.raises(RobotError, match="did not answer the RTDE handshake"):
        probe_rtde("127.0.0.1", silent.getsockname()[1], 0.5)
    assert time.monotonic() - t0 < 2.0
    silent.close()
    free = socket.socket()
    free.bind(("127.0.0.1", 0))
    port = free.getsockname()[1]
    free.close()
    with pytest.raises(RobotError, match="cannot reach"):
        probe_rtde("127.0.0.1", port, 0.5)


def test_probe_skips_other_packages_and_rejects_non_rtde():
    text = b"hello"
    msg = struct.pack(">HB", 3 + 1 + len(text) + 1, 77) + bytes([len(text)]) + text + b"\x01"
    srv, _ = _server(answer=True, preamble=msg)  # a TEXT_MESSAGE before the reply
    probe_rtde("127.0.0.1", srv.getsockname()[1], 2.0)
    srv.close()
    junk = socket.socket()
    junk.bind(("127.0.0.1", 0))
    junk.listen(1)

    def http():
        c, _ = junk.accept()
        c.recv(16)
        c.sendall(b"\x00\x01HTTP/1.1 400")  # size 1 < header: not RTDE

    threading.Thread(target=http, daemon=True).start()
    with pytest.raises(RobotError, match="invalid RTDE package"):
        probe_rtde("127.0.0.1", junk.getsockname()[1], 2.0)
    junk.close()


def test_real_ur_rtde_against_silent_controller_does_not_hang():
    """The real ur_rtde constructor hangs holding the GIL; our RTDE probe must fire first."""
    pytest.importorskip("rtde_receive")
    code = textwrap.dedent("""
        import socket, sys, time
        srv = socket.socket(); srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            srv.bind(("127.0.0.1", 30004))
        except OSError:
            print("PORT-BUSY"); sys.exit(0)
        srv.listen(4)
        from tofprox.robot.ur import URRobot
        from tofprox.errors import RobotError
        t0 = time.monotonic()
        try:
            URRobot("127.0.0.1", connect_timeout_s=1.0, control=False)
        except RobotError as e:
            print("ROBOT-ERROR", round(time.monotonic() - t0, 2), e)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60).stdout
    if "PORT-BUSY" in out:
        pytest.skip("127.0.0.1:30004 is in use on this machine")
    assert "ROBOT-ERROR" in out and "did not answer the RTDE handshake" in out, out


def test_connection_lost_during_movej_is_a_clear_error_and_reconnects_next_call():
    arm = FakeArm()
    robot, counts = make(arm)

    def lost(q, speed, accel, asynchronous=False):
        arm.connected = False
        raise RuntimeError("RTDE control script is not running!")

    robot._ctrl.moveJ = lost
    with pytest.raises(RobotError, match="moveJ failed: RTDE control script is not running"):
        robot.move_to([0.0, -1.5, 0.0, -1.5, 0.0, 0.1], 0.5, 0.5)
    robot.move_to([0.0, -1.5, 0.0, -1.5, 0.0, 0.2], 0.5, 0.5)  # reconnected, fresh interfaces
    assert counts == {"recv": 2, "ctrl": 2} and arm.q[5] == 0.2


def test_controller_timestamps_are_mapped_to_host_time_of_measurement():
    """getTimestamp is s since controller start; joint_state().t must be host monotonic time."""
    t0 = time.monotonic() - 3600.0  # the controller booted an hour ago

    class Clocked(FakeReceive):
        def getTimestamp(self):
            return math.floor((time.monotonic() - t0) / 0.008) * 0.008  # 125 Hz samples

        def getActualQ(self):
            return [self.getTimestamp()] * 6  # q encodes its sample's controller time

    arm = FakeArm()
    robot = URRobot("10.0.0.2", control_factory=lambda h: FakeControl(arm, h),
                    receive_factory=lambda h: Clocked(arm, h), probe=False, control=False)
    errors = []
    for _ in range(200):
        s = robot.joint_state()
        errors.append(s.t - (t0 + s.q[0]))  # host time at which that sample was measured
        time.sleep(0.002)
    # Never earlier than the measurement; later by at most one sample period plus scheduling.
    assert min(errors) > -1e-6 and max(errors[20:]) < 0.012, (min(errors), max(errors))
