# SPDX-License-Identifier: MIT
"""Robot backends behind :class:`tofprox.interfaces.Robot`: ``ur:HOST`` (ur_rtde) and ``sim``.

Use :func:`open_robot`. The simulated robot shares its world and clock with the simulated
sensor, so ``sim`` needs them passed in (see :mod:`tofprox.backends`, which does that).
"""

from __future__ import annotations

from tofprox.errors import ConfigError

__all__ = ["open_robot", "parse_robot_spec"]


def parse_robot_spec(spec: str) -> tuple[str, str | None]:
    """``"ur:HOST"`` → ``("ur", HOST)``, ``"sim"`` → ``("sim", None)``.

    Anything else raises :class:`ConfigError`.
    """
    if spec == "sim":
        return "sim", None
    if spec.startswith("ur:") and len(spec) > 3:
        return "ur", spec[3:]
    raise ConfigError(f"unknown robot {spec!r}",
                      "use 'ur:HOST' (e.g. ur:192.168.1.10) for a UR arm or 'sim' for the "
                      "simulator")


def open_robot(spec: str, envelope=None, *, world=None, clock=None, connect_timeout_s: float = 5.0,
               control: bool = True):
    """Open the robot named by ``spec``.

    Parameters
    ----------
    spec:
        ``"ur:HOST"`` or ``"sim"``.
    envelope:
        :class:`tofprox.sweep.Envelope` guarding every move (None: no guard; commands that move
        always pass one).
    world, clock:
        The simulator's world and clock (``sim`` only).
    connect_timeout_s:
        Deadline for connecting to a UR controller, s.
    control:
        Also open the UR control interface (motion); ``live`` only reads joint states.
    """
    kind, host = parse_robot_spec(spec)
    if kind == "ur":
        from tofprox.robot.ur import URRobot

        return URRobot(host, envelope=envelope, connect_timeout_s=connect_timeout_s,
                       control=control)
    if world is None or clock is None:
        raise ConfigError("robot 'sim' needs the simulator's world and clock",
                          "open it through tofprox.backends.open_backends")
    from tofprox.sim import SimRobot

    return SimRobot(world, clock, envelope=envelope)
