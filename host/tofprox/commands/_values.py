# SPDX-License-Identifier: MIT
"""Value checks for command-line flags and config values, run before any motion or long run.

The argparse ``type=`` functions (:func:`positive_int`, :func:`nonneg_int`, :func:`positive_float`)
refuse a bad flag with argparse's one-line usage error; :func:`require_int` and
:func:`require_float` check the same for a value that came from a config file and raise
:class:`~tofprox.errors.ConfigError` naming the setting.
"""

from __future__ import annotations

import argparse
import math

from tofprox.errors import ConfigError

#: Largest frame count per pose / calibration accepted (the paper takes 50).
MAX_FRAMES = 100_000

from tofprox.zone_models import ZONES

__all__ = ["MAX_FRAMES", "ZONES", "positive_int", "nonneg_int", "positive_float", "channel_list",
           "require_int", "require_float"]


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_int(text: str) -> int:
    """argparse type: a whole number ≥ 1."""
    value = _int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be at least 1")
    return value


def nonneg_int(text: str) -> int:
    """argparse type: a whole number ≥ 0."""
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} must not be negative")
    return value


def channel_list(text: str) -> list[int]:
    """argparse type: channels as ``all`` (the nine zones 1..9), ``5``, ``1,2,3`` or ``1-9``."""
    text = text.strip().lower()
    if text in ("all", "zones"):
        return list(ZONES)
    out: list[int] = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        try:
            a, b = int(lo), int(hi) if sep else int(lo)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a channel list (e.g. all, 5, "
                                             "1,2,3 or 1-9)") from None
        if not (0 <= a <= b <= 9):
            raise argparse.ArgumentTypeError(f"{part.strip()!r}: channels are 0..9 (0 = the "
                                             "reference, 1..9 = zones)")
        out.extend(c for c in range(a, b + 1) if c not in out)
    return sorted(out)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = _float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{value} must be greater than 0")
    return value


def require_int(value, name: str, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int within ``lo..hi``, else :class:`ConfigError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ConfigError(f"{name} = {value!r} is not a whole number", f"set {name} to an integer")
    try:
        as_float = float(value)
        ok = math.isfinite(as_float) and as_float == int(as_float)
    except ValueError:
        ok = False
    if not ok:
        raise ConfigError(f"{name} = {value!r} is not a whole number", f"set {name} to an integer")
    out = int(as_float)
    if (lo is not None and out < lo) or (hi is not None and out > hi):
        span = f"{lo if lo is not None else '-inf'}..{hi if hi is not None else 'inf'}"
        raise ConfigError(f"{name} = {out} is outside {span}", f"set {name} within {span}")
    return out


def require_float(value, name: str, lo: float | None = None, hi: float | None = None,
                  lo_open: bool = False) -> float:
    """``value`` as a finite float within ``lo..hi`` (``lo`` excluded if ``lo_open``)."""
    try:
        out = float(value) if not isinstance(value, bool) else math.nan
    except (TypeError, ValueError):
        out = math.nan
    if not math.isfinite(out):
        raise ConfigError(f"{name} = {value!r} is not a finite number", f"set {name} to a number")
    low_bad = lo is not None and (out <= lo if lo_open else out < lo)
    if low_bad or (hi is not None and out > hi):
        span = (f"{'(' if lo_open else ''}{lo if lo is not None else '-inf'}.."
                f"{hi if hi is not None else 'inf'}")
        raise ConfigError(f"{name} = {out:g} is outside {span}", f"set {name} within {span}")
    return out
