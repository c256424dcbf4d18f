# SPDX-License-Identifier: MIT
"""A simulated clock: time advances only when someone sleeps on it."""

from __future__ import annotations

__all__ = ["SimClock"]


class SimClock:
    """Implements :class:`tofprox.interfaces.Clock` without ever sleeping for real.

    Parameters
    ----------
    start:
        Initial time in s.
    """

    def __init__(self, start: float = 0.0) -> None:
        self._t = float(start)

    def now(self) -> float:
        """Current simulated time in s."""
        return self._t

    def sleep(self, seconds: float) -> None:
        """Advance the clock by ``seconds`` (s); negative values are refused."""
        if seconds < 0:
            raise ValueError(f"cannot sleep a negative time ({seconds} s)")
        self._t += float(seconds)

    def advance_to(self, t: float) -> None:
        """Advance the clock to absolute time ``t`` (s) if it lies in the future."""
        if t > self._t:
            self._t = float(t)
