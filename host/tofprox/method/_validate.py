# SPDX-License-Identifier: MIT
"""Input checks shared by the method: shapes, dtypes, finiteness, with messages that say the fix."""

from __future__ import annotations

import numpy as np

from tofprox.errors import ConfigError

__all__ = ["InvalidInputError", "as_histograms", "as_joint_states"]


class InvalidInputError(ConfigError, ValueError):
    """An array handed to the method has the wrong shape, dtype or values.

    A :class:`tofprox.errors.TofproxError` (with a hint) that is also a ``ValueError``.
    """


def _check_numeric(name: str, arr: np.ndarray) -> None:
    if arr.dtype == bool or arr.dtype.kind not in "iuf":
        raise InvalidInputError(f"{name} must hold real numbers (int or float), got dtype {arr.dtype}",
                                "pass photon counts as an integer or float numpy array")


def as_histograms(hists, n_bins: int, name: str = "hist") -> tuple[np.ndarray, bool]:
    """Return ``(float64 (N, n_bins) array, was_single)`` from one ``(n_bins,)`` or many histograms."""
    arr = np.asarray(hists)
    _check_numeric(name, arr)
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != n_bins:
        raise InvalidInputError(f"{name} must have shape ({n_bins},) or (N, {n_bins}), got {np.shape(hists)}",
                                f"pass full {n_bins}-bin histograms (Frame.histogram()), one per row")
    arr = arr.astype(np.float64, copy=False)
    if not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} contains NaN or infinite counts")
    return arr, single


def as_joint_states(q, joint_indices: tuple[int, ...], n_rows: int | None = None,
                    name: str = "q") -> tuple[np.ndarray, bool]:
    """Return ``(float64 (N, n) array of the model's joints, was_single)``.

    ``q`` may hold all 6 joints (the model's ``joint_indices`` are picked) or only the model's
    ``n`` joints, in radians.
    """
    arr = np.asarray(q)
    _check_numeric(name, arr)
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    n = len(joint_indices)
    if arr.ndim != 2 or arr.shape[1] not in (n, 6):
        raise InvalidInputError(f"{name} must have shape (6,), ({n},), (N, 6) or (N, {n}), "
                                f"got {np.shape(q)}",
                                f"pass joint angles in rad: all 6, or the model's joints {list(joint_indices)}")
    if n_rows is not None and arr.shape[0] != n_rows:
        raise InvalidInputError(f"{name} has {arr.shape[0]} rows but there are {n_rows} histograms",
                                "pass one joint state per histogram")
    if arr.shape[1] == 6 and n != 6:
        arr = arr[:, list(joint_indices)]
    arr = arr.astype(np.float64, copy=False)
    if not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} contains NaN or infinite joint angles")
    return arr, single
