# SPDX-License-Identifier: MIT
"""Helpers for tests that drive the real ur_rtde client against the emulator."""

from __future__ import annotations

import math
import select
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

try:
    import rtde_control  # noqa: F401

    HAVE_UR_RTDE = True
except ImportError:  # pragma: no cover - the test extra installs it
    HAVE_UR_RTDE = False

needs_ur_rtde = pytest.mark.skipif(not HAVE_UR_RTDE, reason="ur-rtde is not installed "
                                   "(pip install -e '.[test]')")


def run_client(code: str, timeout_s: float = 30.0, drop=None) -> subprocess.CompletedProcess:
    """Run ``code`` (which uses the real ur_rtde client) in a fresh interpreter, bounded.

    ``drop=(emulator, command)``: once the code prints a line, send ``command`` to the emulator
    and a line to the code's stdin (it waits for it), then collect its output.
    """
    if drop is None:
        return subprocess.run([sys.executable, "-c", textwrap.dedent(code)],
                              capture_output=True, text=True, timeout=timeout_s)
    emu, command = drop
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], text=True,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        if not select.select([proc.stdout], [], [], timeout_s)[0]:
            raise subprocess.TimeoutExpired(proc.args, timeout_s)
        first = proc.stdout.readline()
        emu.send(command)
        out, err = proc.communicate("go\n", timeout=timeout_s)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    return subprocess.CompletedProcess(proc.args, proc.returncode, first + out, err)

#: The sweep config the end-to-end tests use (4 poses, 3 frames each, simulated sensor).
SWEEP_TOML = Path(__file__).with_name("ur-sweep.toml")
#: Its base pose, rad: the emulator starts there.
BASE_Q = [math.radians(x) for x in (0, -90, 90, -90, -45, 0)]


def tofprox_argv(*args: str) -> list[str]:
    """argv running the tofprox CLI in a fresh interpreter."""
    return [sys.executable, "-m", "tofprox", *args]


def run_tofprox(*args: str, timeout_s: float = 90.0) -> subprocess.CompletedProcess:
    """Run the tofprox CLI, bounded in time."""
    return subprocess.run(tofprox_argv(*args), capture_output=True, text=True,
                          timeout=timeout_s)


def sweep_args(host: str, out: Path, *extra: str) -> list[str]:
    return ["sweep", "--config", str(SWEEP_TOML), "--robot", f"ur:{host}", "--sensor", "sim",
            "-o", str(out), "--no-progress", *extra]


def stored_poses(path: Path) -> dict[int, int]:
    """{pose index: number of frames (measurements) stored for it} of a capture store (read
    with sqlite3); a sweep of several channels stores one histogram per channel per frame."""
    import sqlite3

    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        rows = con.execute("SELECT p.pose_index, COUNT(DISTINCT f.frame_index) FROM poses p "
                           "LEFT JOIN "
                           "frames f ON f.pose_index = p.pose_index GROUP BY p.pose_index")
        return {int(i): int(n) for i, n in rows}
    finally:
        con.close()
