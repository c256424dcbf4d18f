# SPDX-License-Identifier: MIT
"""Cross-language round trip over a real pseudo-terminal opened through pyserial.

Python encodes → the C++ echo device (FrameDecoder + generated decode + generated encode +
streaming FrameEncoder) decodes and re-encodes → Python decodes. Every message type.
"""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest

from protocol_support import build, load_vectors
from tofprox import protocol as p
from tofprox.link import SerialLink


class EchoSession:
    """The echo device on the master side of a pty, the host's SerialLink on the slave side."""

    def __init__(self, echo_device, pty_pair) -> None:
        self.pty = pty_pair
        self.proc = subprocess.Popen([str(echo_device)], stdin=pty_pair.master, stdout=pty_pair.master,
                                     stderr=subprocess.PIPE)
        os.close(pty_pair.master)  # the child holds the master now; our copy would keep it alive
        pty_pair.master = -1
        self.link = SerialLink(pty_pair.path, read_timeout_s=0.02, reconnect=False)
        self.link.open()
        self.stderr: str | None = None

    def finish(self) -> str:
        """Hang up (the echo device sees EOF and exits); return its stderr (its counters)."""
        if self.stderr is None:
            self.link.close()
            os.close(self.pty.slave)
            self.pty.slave = -1
            try:
                self.proc.wait(timeout=10)
            finally:
                if self.proc.poll() is None:
                    self.proc.kill()
            self.stderr = self.proc.stderr.read().decode() if self.proc.stderr else ""
        return self.stderr


@pytest.fixture
def echo(echo_device, pty_pair):
    session = EchoSession(echo_device, pty_pair)
    yield session
    stderr = session.finish()
    assert "AddressSanitizer" not in stderr and "runtime error" not in stderr, stderr
    assert session.proc.returncode == 0, stderr


def _vector_messages():
    return [build(v) for v in load_vectors()["messages"]]


def test_every_message_type_round_trips_through_cpp(echo):
    link = echo.link
    msgs = _vector_messages()
    assert {type(m) for m in msgs} == set(p.MESSAGES)
    for msg in msgs:
        sent = link.send(msg)
        got = link.receive(timeout_s=5.0)
        assert got == sent, type(msg).__name__
    assert link.decoder.counters.dropped() == 0


def test_random_messages_round_trip_in_windows(echo):
    link = echo.link
    rng = np.random.default_rng(20261214)
    sent, got = [], []
    for i in range(60):
        n = int(rng.integers(0, 129))
        h = p.Histogram(sensor=int(rng.integers(0, 4)), channel=int(rng.integers(0, 10)), frame_seq=i,
                        t_start_us=int(rng.integers(0, 2**32)), t_end_us=int(rng.integers(0, 2**32)),
                        first_bin=int(rng.integers(0, 128)),
                        counts=tuple(int(x) for x in rng.integers(0, 2**24, size=n)))
        sent.append(link.send(h))
        text = "".join(chr(int(c)) for c in rng.integers(32, 127, size=int(rng.integers(0, 97))))
        sent.append(link.send(p.Log(level=p.LogLevel.INFO, text=text)))
        if len(sent) % 20 == 0:  # 20 frames in flight: well inside what a pty buffers
            got += [link.receive(timeout_s=5.0) for _ in range(20)]
    assert got == sent
    assert link.decoder.counters.dropped() == 0
    assert f"echoed={len(sent)} frames={len(sent)} bad_cobs=0" in echo.finish()


def test_cpp_drops_corrupted_frames_and_keeps_going(echo):
    link = echo.link
    good = link.send(p.Ping())
    bad = bytearray(p.encode(p.Ping(seq=99)))
    bad[2] ^= 0x40
    link._serial.write(bytes(bad) + b"\x13\x37\x00")  # noqa: SLF001 - raw bytes on purpose
    after = link.send(p.Stop())
    assert link.receive(timeout_s=5.0) == good
    assert link.receive(timeout_s=5.0) == after
    assert link.receive(timeout_s=0.2) is None
    stderr = echo.finish()
    assert "echoed=2 frames=2 bad_cobs=1 too_short=0 bad_crc=1 unknown_id=0" in stderr, stderr
