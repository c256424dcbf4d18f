# SPDX-License-Identifier: MIT
"""Detector rows of the side-by-side and field-of-view tables, and their matched points.

A row is a detector ("paper" or "tofprox") reading either the centre zone ("paper", "tofprox")
or all nine zones fused into the closest object ("paper, 9 zones", "tofprox, 9 zones":
one model and one calibration per zone from the same sweep, the same (t, c) for every zone,
:class:`tofprox.method.ZoneFusion`). Every row reads the same frames: the centre zone of a
nine-zone capture is the one-zone rows' frame.

A row's operating point is matched as the paper's is (:func:`matched_point`): the most
permissive (t, c) whose FPR on the robot-only captures is ≤ 0.002 — for a nine-zone row the
FPR of the fused decision. No object capture is looked at.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from tofprox.evaluate.context import Captures, Context
from tofprox.evaluate.experiments import MATCHED_FPR, matched_operating_point

__all__ = ["Row", "rows", "runner", "margins", "matched_point"]

Run = Callable[..., dict[str, np.ndarray]]


@dataclass(frozen=True)
class Row:
    """A detector row: ``detector`` "paper" | "tofprox", ``zones`` 1 (centre) or 9 (fused)."""

    detector: str
    zones: int = 1

    @property
    def name(self) -> str:
        return self.detector if self.zones == 1 else f"{self.detector}, {self.zones} zones"


def rows(ctx: Context) -> list[Row]:
    """The rows of a run: each configured detector on the centre zone, then on every zone when
    ``[scene].zones`` is 9."""
    methods = ctx.cfg.methods()
    out = [Row(m) for m in methods]
    if ctx.cfg["scene"]["zones"] > 1:
        out += [Row(m, ctx.cfg["scene"]["zones"]) for m in methods]
    return out


def runner(ctx: Context, row: Row, subsample: int = 1, which: str = "main", variant: Any = None) -> Run:
    """``run(caps, **params)`` -> detections of ``row`` on the setup's model(s) sub-sampled by
    ``subsample`` (:meth:`Context.detect` / :meth:`Context.detect_zones`)."""
    if row.zones == 1:
        model = ctx.model(subsample, which=which)
        return lambda caps, **p: ctx.detect(caps, model, which=which, detector=row.detector,
                                            variant=variant, **p)
    if variant is not None:
        raise ValueError("feature variants are scored on the centre zone only")
    return lambda caps, **p: ctx.detect_zones(caps, subsample, which, detector=row.detector, **p)


def margins(ctx: Context, row: Row, subsample: int = 1, which: str = "main",
            variant: Any = None) -> Callable[[Captures, list], np.ndarray]:
    """``margins(caps, c_values)`` -> the row's decision margins (:meth:`Context.margins`,
    :meth:`Context.zone_margins`): detected at (t, c_values[k]) exactly when ``< t``."""
    if row.zones == 1:
        model = ctx.model(subsample, which=which)
        return lambda caps, cs: ctx.margins(caps, model, cs, which, row.detector, variant)
    if variant is not None:
        raise ValueError("feature variants are scored on the centre zone only")
    return lambda caps, cs: ctx.zone_margins(caps, cs, subsample, which, row.detector)


def matched_point(ctx: Context, row: Row, neg: Captures, subsample: int = 1, key: str = "robot_only",
                  c_values: list | None = None, variant: Any = None, variant_label: str = "") -> dict:
    """The row's matched (t, c) on the robot-only captures ``neg`` (named ``key``), remembered
    for the run in :attr:`Context.matched` so that side_by_side and fov share one search."""
    memo = (row, subsample, key, tuple(c_values or ()), variant_label)
    if memo not in ctx.matched:
        chosen, _ = matched_operating_point(ctx, None, neg, MATCHED_FPR, c_values=c_values,
                                            margins=margins(ctx, row, subsample, variant=variant))
        ctx.matched[memo] = chosen
    return ctx.matched[memo]
