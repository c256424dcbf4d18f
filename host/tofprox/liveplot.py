# SPDX-License-Identifier: MIT
"""Plots of one frame's detection: histogram, expected band μ ± 3σ, flagged bins, distance.

:func:`draw_frame` draws into any matplotlib Axes (the demo's PNG uses it with Agg);
:class:`LivePlot` redraws it for ``live --plot`` / ``replay --plot`` (needs a display);
:class:`PlotFile` writes a PNG at the end for headless runs (``--plot-out FILE.png``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from tofprox.errors import ConfigError

__all__ = ["frame_view", "draw_frame", "LivePlot", "PlotFile"]


def frame_view(model: Any, detector: Any, hist: np.ndarray, q: np.ndarray, detection: Any) -> dict:
    """The arrays to plot for one frame, in the detector's (preprocessed) units.

    Returns a dict with ``bins`` (absolute bin indices of the detection range), ``observed``
    (calibrated, ambient-removed, normalised histogram), ``mu``, ``sigma`` (√ of the variance
    the detector uses, floor included), ``flagged`` (p < t), ``distance_m`` and ``bin_to_m``.
    """
    model = getattr(detector, "model", model)  # the zone's own model when several are watched
    p, h, inside = detector.likelihood(hist, q)
    p, h = p[0], h[0]
    base = getattr(detector.params, "base", detector.params)  # tofprox's detector: TofproxParams
    first = base.detection_bins[0]
    bins = np.arange(first, first + len(p))
    if hasattr(detector, "expected"):  # tofprox's detector: its own expected mean and variance
        _, mu, var, _ = detector.expected(np.asarray(hist)[None], np.asarray(q)[None])
        mu, var = mu[0], np.maximum(var[0], detector.variance_floor)
    else:
        mu, var = model.expected(q)
        cols = slice(first - model.bins[0], first - model.bins[0] + len(p))
        mu, var = mu[cols], np.maximum(var[cols], detector.variance_floor)
    m = detector.params.bin_to_distance
    return {"bins": bins, "observed": h, "mu": mu, "sigma": np.sqrt(var),
            "flagged": p < base.t,
            "distance_m": None if detection is None else getattr(detection, "distance_m", None),
            "bin_to_m": (m.slope_m_per_bin, m.intercept_m)}


def draw_frame(ax, model: Any, detector: Any, hist: np.ndarray, q: np.ndarray,
               detection: Any) -> None:
    """Draw one frame's histogram, expected band μ ± 3σ, flagged bins and detected distance."""
    v = frame_view(model, detector, hist, q, detection)
    b = v["bins"]
    ax.fill_between(b, v["mu"] - 3 * v["sigma"], v["mu"] + 3 * v["sigma"], step="mid",
                    color="tab:blue", alpha=0.25, label="expected μ ± 3σ (robot only)")
    ax.step(b, v["mu"], where="mid", color="tab:blue", lw=1)
    ax.step(b, v["observed"], where="mid", color="k", lw=1.2, label="observed")
    if np.any(v["flagged"]):
        ax.plot(b[v["flagged"]], v["observed"][v["flagged"]], "s", color="tab:orange", ms=3,
                label="flagged bins (p < t)")
    d = v["distance_m"]
    if d is not None and v["bin_to_m"] is not None:
        slope, intercept = v["bin_to_m"]
        ax.axvline((d - intercept) / slope, color="tab:red", lw=1.5,
                   label=f"detected {d * 100:.1f} cm")
    ax.set_xlabel("bin")
    ax.set_ylabel("preprocessed counts")
    ax.legend(loc="upper right", fontsize=8)


class LivePlot:
    """An interactive window redrawn (at most ``max_hz`` times a second) as records arrive.

    Parameters
    ----------
    model:
        The reference model.
    processor:
        The :class:`tofprox.live.LiveProcessor`; its ``last`` frame is drawn.
    """

    def __init__(self, model: Any, processor: Any, max_hz: float = 5.0) -> None:
        import matplotlib.pyplot as plt

        if "agg" in plt.get_backend().lower():
            raise ConfigError("--plot needs a display, but matplotlib uses the non-interactive "
                              f"{plt.get_backend()!r} backend",
                              "run on a desktop session (DISPLAY set) or set MPLBACKEND=TkAgg; "
                              "the JSON lines work without --plot")
        self.plt = plt
        self.model = model
        self.processor = processor
        self.period = 1.0 / max_hz
        self._last_draw = 0.0
        plt.ion()
        self.fig, self.ax = plt.subplots(figsize=(8, 4))

    def update(self, record: dict) -> None:
        now = time.monotonic()
        if now - self._last_draw < self.period or self.processor.last is None:
            return
        hist, q, det = self.processor.last
        if q is None:
            return
        self._last_draw = now
        self.ax.clear()
        draw_frame(self.ax, self.model, self.processor.detector, hist, q, det)
        d = record.get("distance_m")
        self.ax.set_title(f"seq {record['seq']}: " + ("no object" if d is None else
                                                      f"object at {d * 100:.1f} cm"))
        self.fig.canvas.draw_idle()
        self.plt.pause(0.001)


class PlotFile:
    """``--plot-out FILE.png``: the detected distance over time and one frame, written on close.

    The frame drawn is the last one with a detection (else the last one with a joint state).
    Needs no display (matplotlib's Agg backend). Refuses to overwrite an existing file.
    """

    def __init__(self, path, model: Any, processor: Any) -> None:
        from pathlib import Path

        self.path = Path(path)
        if self.path.exists():
            raise ConfigError(f"--plot-out {self.path} already exists", "choose another file")
        if self.path.suffix.lower() != ".png":
            raise ConfigError(f"--plot-out {self.path}: writes a PNG", "name it FILE.png")
        self.model, self.processor = model, processor
        self.t: list[float] = []
        self.d: list[float] = []
        self.shown: tuple | None = None

    def update(self, record: dict) -> None:
        d = record.get("distance_m")
        self.t.append(float(record["t"]))
        self.d.append(np.nan if d is None else float(d))
        last = self.processor.last
        if last is not None and last[1] is not None and last[2] is not None:
            if d is not None or self.shown is None or self.shown[1].get("distance_m") is None:
                self.shown = (last, record, self.processor.detector)  # the zone's, with --zones

    def close(self) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        ax = axes[0]
        t = np.asarray(self.t) - (self.t[0] if self.t else 0.0)
        ax.plot(t, self.d, ".", ms=4)
        ax.set_xlabel("time since the first measurement (s)")
        ax.set_ylabel("detected distance (m)")
        ax.set_title(f"{np.count_nonzero(~np.isnan(self.d))} of {len(self.d)} measurements "
                     "with an object")
        if self.shown is not None:
            (hist, q, det), rec, detector = self.shown
            draw_frame(axes[1], self.model, detector, hist, q, det)
            axes[1].set_title(f"seq {rec['seq']}")
        fig.tight_layout()
        fig.savefig(self.path, dpi=100)
        plt.close(fig)
