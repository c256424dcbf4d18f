# SPDX-License-Identifier: MIT
"""Exception types shared across tofprox.

Every error a user can see names the problem and, where there is one, the fix.
"""

__all__ = ["TofproxError", "ConfigError", "DeviceError", "RobotError", "OutOfRangeError"]


class TofproxError(Exception):
    """Base class of every error tofprox raises on purpose.

    Parameters
    ----------
    message:
        What went wrong, in one sentence.
    hint:
        What the user can do about it (optional).
    """

    def __init__(self, message: str, hint: str | None = None) -> None:
        self.message = message
        self.hint = hint
        super().__init__(message if hint is None else f"{message}\n  fix: {hint}")


class ConfigError(TofproxError):
    """A configuration value or file is invalid."""


class DeviceError(TofproxError):
    """The sensor device (serial port, firmware, chip) failed or is incompatible."""


class RobotError(TofproxError):
    """The robot backend failed, refused a motion, or cannot be reached."""


class OutOfRangeError(TofproxError):
    """A joint state lies outside the range the reference model was sampled on."""
