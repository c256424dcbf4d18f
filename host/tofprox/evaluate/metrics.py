# SPDX-License-Identifier: MIT
"""Rates, binned rates and distance errors, computed from per-capture detection arrays."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rate", "wilson_interval", "binned_rate", "mean_abs_error", "Rate"]


class Rate(dict):
    """A detection rate with its counts: ``{"rate", "k", "n", "lo", "hi"}`` (JSON-friendly).

    ``rate`` is NaN when ``n`` is 0; ``lo``/``hi`` is the 95 % Wilson score interval.
    """


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion ``k / n`` (NaN, NaN if ``n`` is 0)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def rate(detected: np.ndarray) -> Rate:
    """Fraction of True in a boolean array, with counts and a Wilson interval."""
    detected = np.asarray(detected, dtype=bool)
    n = int(detected.size)
    k = int(detected.sum())
    lo, hi = wilson_interval(k, n)
    return Rate(rate=(k / n if n else math.nan), k=k, n=n, lo=lo, hi=hi)


def binned_rate(values: np.ndarray, detected: np.ndarray, edges: np.ndarray) -> list[Rate]:
    """Detection rate per bin of ``values`` (bins ``[edges[i], edges[i+1])``, last one closed)."""
    values = np.asarray(values, dtype=float)
    detected = np.asarray(detected, dtype=bool)
    idx = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, len(edges) - 2)
    inside = (values >= edges[0]) & (values <= edges[-1])
    return [rate(detected[inside & (idx == i)]) for i in range(len(edges) - 1)]


def mean_abs_error(estimate: np.ndarray, truth: np.ndarray) -> dict:
    """Mean absolute error over rows where ``estimate`` is finite: ``{"mae", "median", "n"}``.

    Units follow the inputs (the experiments pass metres and report centimetres).
    """
    estimate = np.asarray(estimate, dtype=float)
    truth = np.asarray(truth, dtype=float)
    ok = np.isfinite(estimate) & np.isfinite(truth)
    err = np.abs(estimate[ok] - truth[ok])
    if err.size == 0:
        return {"mae": math.nan, "median": math.nan, "bias": math.nan, "n": 0}
    return {"mae": float(err.mean()), "median": float(np.median(err)),
            "bias": float(np.mean(estimate[ok] - truth[ok])), "n": int(err.size)}


def in_cm(mae: dict) -> dict:
    """:func:`mean_abs_error` of metres in centimetres (``n`` unchanged)."""
    return {k: (v * 100 if k != "n" else v) for k, v in mae.items()}
