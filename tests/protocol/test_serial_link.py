# SPDX-License-Identifier: MIT
"""SerialLink over pyserial URLs and real pseudo-terminals: errors, timeouts, unplug/replug."""

from __future__ import annotations

import os
import threading
import time

import pytest

from protocol_support import PtyPair
from tofprox import protocol as p
from tofprox.errors import DeviceError
from tofprox.link import SerialLink


def test_missing_port_is_a_clear_error(tmp_path):
    with pytest.raises(DeviceError, match=r"serial port .*ttyNOPE does not exist") as err:
        SerialLink(str(tmp_path / "ttyNOPE")).open()
    assert "available ports" in err.value.hint


def test_busy_port_is_a_clear_error(pty_pair):
    with SerialLink(pty_pair.path):
        with pytest.raises(DeviceError, match="is busy") as err:
            SerialLink(pty_pair.path).open()
    assert "close the other program" in err.value.hint


def test_invalid_url_is_a_clear_error():
    with pytest.raises(DeviceError, match="invalid serial port or URL"):
        SerialLink("nosuchscheme://x").open()


def test_loop_url_round_trip_and_receive_timeout():
    with SerialLink("loop://") as link:
        a = link.send(p.Ping())
        b = link.send(p.GetInfo())
        assert (a.seq, b.seq) == (0, 1)
        assert link.receive(timeout_s=1.0) == a
        assert link.receive(timeout_s=1.0) == b
        t0 = time.monotonic()
        assert link.receive(timeout_s=0.2) is None
        waited = time.monotonic() - t0
        # It waits the whole timeout (same monotonic clock as the link's deadline, so exact) and
        # then returns; the upper bound only catches a timeout that is ignored, not a slow machine.
        assert 0.2 <= waited < 0.2 + 5.0


def test_messages_raises_after_idle_timeout():
    with SerialLink("loop://") as link:
        link.send(p.Stop())
        it = link.messages(idle_timeout_s=0.2)
        assert isinstance(next(it), p.Stop)
        with pytest.raises(DeviceError, match="no message from the device"):
            next(it)


def test_use_before_open_is_an_error():
    with pytest.raises(DeviceError, match="not open"):
        SerialLink("loop://").receive(0.1)
    with pytest.raises(DeviceError, match="not open") as err:
        SerialLink("loop://").send(p.Ping())
    assert "open()" in err.value.hint
    with pytest.raises(DeviceError, match="not open"):
        next(SerialLink("loop://").messages(idle_timeout_s=0.1))


def test_use_after_close_is_an_error():
    link = SerialLink("loop://").open()
    link.close()
    assert not link.is_open
    with pytest.raises(DeviceError, match="not open"):
        link.send(p.Ping())


def test_a_frame_split_by_the_port_and_garbage_between_frames_are_handled():
    with SerialLink("loop://") as link:
        a = p.encode(p.Histogram(sensor=0, channel=5, frame_seq=1, t_start_us=1, t_end_us=2, first_bin=1,
                                 counts=(9,) * 80, seq=3))
        link._serial.write(b"\x13\x37\x00" + a[:40])  # noqa: SLF001 - raw bytes on purpose
        assert link.receive(timeout_s=0.1) is None
        link._serial.write(a[40:])  # noqa: SLF001
        got = link.receive(timeout_s=1.0)
        assert isinstance(got, p.Histogram) and got.counts == (9,) * 80 and got.seq == 3
        assert link.decoder.counters.dropped() == 1  # the garbage, counted, not delivered


class FakeDevice(threading.Thread):
    """Writes a HISTOGRAM every 5 ms to a pty master until stopped."""

    def __init__(self, master: int, first_seq: int) -> None:
        super().__init__(daemon=True)
        self.master = master
        self.seq = first_seq
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.is_set():
            h = p.Histogram(sensor=0, channel=5, frame_seq=self.seq, t_start_us=0, t_end_us=1, first_bin=1,
                            counts=(self.seq & 0xFFFFFF,) * 80, seq=self.seq & 0xFF)
            try:
                os.write(self.master, p.encode(h))
            except OSError:
                return
            self.seq += 1
            time.sleep(0.005)


def _unplug(pair: PtyPair, device: FakeDevice, link_path) -> None:
    device.stop.set()
    device.join()
    os.unlink(link_path)  # the device node disappears...
    pair.close()  # ...and the other end hangs up


def test_unplug_and_replug_during_a_stream(tmp_path):
    dev_path = tmp_path / "ttyTOF"
    first = PtyPair()
    os.symlink(first.path, dev_path)
    device = FakeDevice(first.master, first_seq=0)
    device.start()
    events: list[str] = []
    second: list = []
    link = SerialLink(str(dev_path), read_timeout_s=0.02, reconnect_timeout_s=10.0, on_event=events.append)
    try:
        link.open()
        before = [link.receive(timeout_s=5.0) for _ in range(5)]
        assert all(isinstance(m, p.Histogram) for m in before)

        def replug() -> None:
            time.sleep(0.5)  # unplugged for half a second
            pair = PtyPair()
            os.symlink(pair.path, dev_path)
            dev = FakeDevice(pair.master, first_seq=1000)
            second.extend([pair, dev])
            dev.start()

        _unplug(first, device, dev_path)
        threading.Thread(target=replug, daemon=True).start()
        after = []
        deadline = time.monotonic() + 10.0
        while len(after) < 5 and time.monotonic() < deadline:
            m = link.receive(timeout_s=1.0)
            if m is not None and m.frame_seq >= 1000:
                after.append(m)
        assert [m.frame_seq for m in after] == list(range(after[0].frame_seq, after[0].frame_seq + 5))
        assert link.disconnects == 1 and link.reconnects == 1
        assert any("disconnected" in e for e in events) and any("reconnected" in e for e in events)
    finally:
        link.close()
        if second:
            second[1].stop.set()
            second[1].join()
            second[0].close()


def test_unplug_without_reconnect_raises(tmp_path):
    dev_path = tmp_path / "ttyTOF"
    pair = PtyPair()
    os.symlink(pair.path, dev_path)
    device = FakeDevice(pair.master, first_seq=0)
    device.start()
    with SerialLink(str(dev_path), read_timeout_s=0.02, reconnect=False) as link:
        assert link.receive(timeout_s=5.0) is not None
        _unplug(pair, device, dev_path)
        with pytest.raises(DeviceError, match="disconnected"):
            for _ in range(1000):
                link.receive(timeout_s=0.05)


def test_device_that_never_comes_back_raises(tmp_path):
    dev_path = tmp_path / "ttyTOF"
    pair = PtyPair()
    os.symlink(pair.path, dev_path)
    device = FakeDevice(pair.master, first_seq=0)
    device.start()
    events: list[str] = []
    with SerialLink(str(dev_path), read_timeout_s=0.02, reconnect_timeout_s=0.5, on_event=events.append) as link:
        assert link.receive(timeout_s=5.0) is not None
        _unplug(pair, device, dev_path)
        with pytest.raises(DeviceError, match="did not come back within 0.5 s"):
            for _ in range(1000):
                link.receive(timeout_s=0.05)
    assert events and "disconnected" in events[0]


def test_idle_timeout_does_not_count_the_time_unplugged(tmp_path):
    dev_path = tmp_path / "ttyTOF"
    first = PtyPair()
    os.symlink(first.path, dev_path)
    device = FakeDevice(first.master, first_seq=0)
    device.start()
    second: list = []
    link = SerialLink(str(dev_path), read_timeout_s=0.02, reconnect_timeout_s=10.0)
    try:
        link.open()
        it = link.messages(idle_timeout_s=0.2)
        assert isinstance(next(it), p.Histogram)

        def replug() -> None:
            time.sleep(0.5)  # unplugged for longer than the idle timeout
            pair = PtyPair()
            os.symlink(pair.path, dev_path)
            dev = FakeDevice(pair.master, first_seq=1000)
            second.extend([pair, dev])
            dev.start()

        _unplug(first, device, dev_path)
        threading.Thread(target=replug, daemon=True).start()
        for _ in range(10_000):  # old buffered frames first, then the replugged device's
            m = next(it)
            if m.frame_seq >= 1000:
                break
        assert m.frame_seq >= 1000 and link.reconnects == 1
    finally:
        link.close()
        if second:
            second[1].stop.set()
            second[1].join()
            second[0].close()
