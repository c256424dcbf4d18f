# SPDX-License-Identifier: MIT
"""The reference model: per-pose mean M and variance V of the robot-only histogram over joint space.

Two readings of the paper, kept explicit (architecture.md):

1. Calibration adds ``h_calib = M_1 - h_ref`` to the **raw** histogram before preprocessing, so
   the model keeps the raw 128-bin mean of the first reference pose (``m1_raw``) besides the
   statistics used for detection.
2. The paper's σ_q is squared in the likelihood, so the model stores the per-bin **variance** V
   and the detector uses σ² = interpolated V (V is interpolated, not √V).

M and V cover the whole preprocessing window (``bins``, e.g. 1..80), so trimming is a choice of
the detector; the preprocessing (on/off, KDE bandwidth, window) is fixed at build time and stored,
and the detector refuses parameters that do not match it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tofprox.errors import ConfigError, OutOfRangeError
from tofprox.method._interpolate import (DelaunayInterpolator, GridSpec, KuhnInterpolator,
                                         NearestInterpolator, blend)
from tofprox.method._params import N_BINS, DetectionParams
from tofprox.method._preprocess import remove_ambient
from tofprox.method._validate import InvalidInputError, as_joint_states

__all__ = ["ReferenceModel", "MODEL_FORMAT_VERSION", "pose_statistics"]

#: Version of the saved model file; bumped on any incompatible change.
MODEL_FORMAT_VERSION = 1
_FORMAT_NAME = "tofprox.reference_model"


def pose_statistics(hists: np.ndarray, params: DetectionParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Statistics of the frames of one pose.

    Parameters
    ----------
    hists : (F, 128) raw counts, F >= 2 frames at one joint state.
    params : preprocessing settings (``preprocess``, ``kde_sigma``, ``window``).

    Returns
    -------
    mean : (w,) per-bin mean over the window (preprocessed units, or counts if preprocessing is off).
    var : (w,) per-bin sample variance (ddof=1) in the same units squared.
    scale : (F,) L1 norm of each offset-free frame in counts (ones if preprocessing is off).
    """
    hists = np.asarray(hists, dtype=np.float64)
    if hists.ndim != 2 or hists.shape[1] != N_BINS or hists.shape[0] < 2:
        raise InvalidInputError(f"a pose needs (F, {N_BINS}) histograms with F >= 2, got {hists.shape}",
                                "capture several frames per pose so the variance can be estimated")
    w0, w1 = params.window
    window = hists[:, w0:w1 + 1]
    if params.preprocess:
        window, _, scale = remove_ambient(window, params.kde_sigma)
    else:
        scale = np.ones(len(window))
    return window.mean(axis=0), window.var(axis=0, ddof=1), scale


@dataclass
class ReferenceModel:
    """Per-pose statistics of robot-only histograms, with interpolation over joint space.

    Attributes
    ----------
    J : (P, n) sampled joint states, rad (only the joints in ``joint_indices``).
    M, V : (P, w) per-bin mean and variance over ``bins``.
    joint_indices : which of the robot's 6 joints the columns of J are (0-based).
    bins : inclusive absolute bin range of M and V (the preprocessing window).
    m1_raw : (128,) raw per-bin mean of the first reference pose J_1 (for calibration).
    j1 : (n,) joint state of the first reference pose, rad.
    preprocessing : {"preprocess": bool, "kde_sigma": float} used to build M and V.
    scale_counts : typical L1 norm (counts) of the offset-free reference histograms (1.0 without
        preprocessing); converts the variance floor from counts² to model units.
    n_frames : (P,) frames averaged per pose.
    grid : the regular grid of J, or None for scattered samples.
    metadata : sensor_id, firmware_version, protocol_version, boot_counter, sweep spec, ...
    """

    J: np.ndarray
    M: np.ndarray
    V: np.ndarray
    joint_indices: tuple[int, ...]
    bins: tuple[int, int]
    m1_raw: np.ndarray
    j1: np.ndarray
    preprocessing: dict
    scale_counts: float
    n_frames: np.ndarray
    grid: GridSpec | None = None
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.J = np.ascontiguousarray(self.J, dtype=np.float64)
        self.M = np.ascontiguousarray(self.M, dtype=np.float64)
        self.V = np.ascontiguousarray(self.V, dtype=np.float64)
        self.m1_raw = np.asarray(self.m1_raw, dtype=np.float64)
        self.j1 = np.asarray(self.j1, dtype=np.float64)
        self.n_frames = np.asarray(self.n_frames, dtype=np.int64)
        self.joint_indices = tuple(int(j) for j in self.joint_indices)
        self.bins = (int(self.bins[0]), int(self.bins[1]))
        P, n = self.J.shape
        w = self.bins[1] - self.bins[0] + 1
        if self.M.shape != (P, w) or self.V.shape != (P, w):
            raise InvalidInputError(f"M and V must be ({P}, {w}) for {P} poses and bins {self.bins}, "
                                    f"got {self.M.shape} and {self.V.shape}")
        if len(self.joint_indices) != n or self.m1_raw.shape != (N_BINS,) or self.j1.shape != (n,):
            raise InvalidInputError("joint_indices, m1_raw (128,) and j1 (n,) do not match J "
                                    f"({n} joints): {self.joint_indices}, {self.m1_raw.shape}, {self.j1.shape}")
        if (self.V < 0).any() or not np.isfinite(self.M).all() or not np.isfinite(self.V).all():
            raise InvalidInputError("M and V must be finite and V >= 0")
        if self.grid is not None and tuple(self.grid.joints) != self.joint_indices:
            raise ConfigError(f"grid joints {self.grid.joints} differ from joint_indices {self.joint_indices}")
        self._interpolators: dict = {}

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_arrays(cls, J, hists, *, params: DetectionParams | None = None,
                    joint_indices=(3, 4, 5), grid: GridSpec | dict | None = None,
                    metadata: dict | None = None, first_pose: int = 0) -> ReferenceModel:
        """Build a model from raw frames.

        Parameters
        ----------
        J : (P, n) or (P, 6) joint states in rad, one per pose (in capture order).
        hists : (P, F, 128) raw counts, F >= 2 frames per pose.
        params : preprocessing settings; the detector must use the same ones.
        joint_indices : the model's joints (0-based of 6); J's columns if J has n columns.
        grid : a :class:`GridSpec` (or its dict) if J is a regular grid; None = infer it from J
            if J forms a full grid, else scattered (Delaunay). Poses are reordered to grid order.
        first_pose : row of J/hists that is the first reference pose J_1 (calibration pose).
        """
        params = params or DetectionParams()
        hists = np.asarray(hists)
        if hists.ndim != 3 or hists.shape[2] != N_BINS:
            raise InvalidInputError(f"hists must be (P, F, {N_BINS}) raw counts, got {hists.shape}",
                                    "stack the frames of every pose: hists[pose, frame, bin]")
        if hists.dtype == bool or hists.dtype.kind not in "iuf":
            raise InvalidInputError(f"hists must be numeric counts, got dtype {hists.dtype}")
        Jsel, _ = as_joint_states(J, tuple(joint_indices), n_rows=hists.shape[0], name="J")
        stats = [pose_statistics(h, params) for h in hists]
        M = np.stack([s[0] for s in stats])
        V = np.stack([s[1] for s in stats])
        scale = float(np.median(np.concatenate([s[2] for s in stats])))
        n_frames = np.full(len(hists), hists.shape[1])
        m1 = hists[first_pose].astype(np.float64).mean(axis=0)
        return cls._assemble(Jsel, M, V, tuple(joint_indices), params, m1, Jsel[first_pose],
                             scale, n_frames, grid, metadata or {})

    @classmethod
    def from_store(cls, store, *, params: DetectionParams | None = None, progress: bool = True,
                   joint_indices=(3, 4, 5), channel: int | None = None) -> ReferenceModel:
        """Build a model from a capture store (``.meta`` dict and ``.poses()`` iterator).

        ``channel`` (0 = reference, 1..9 = zones): the channel whose histograms are modelled,
        default the sweep's detection channel; a channel the sweep did not record raises
        :class:`ConfigError` naming those it did. It is kept as ``metadata["channel"]``, the
        channel calibration and ``live`` then read. The pose with the lowest ``pose_index`` is
        J_1. ``meta["grid"]`` (if present) gives the joints and the grid; otherwise
        ``joint_indices`` and scattered interpolation are used. An adaptive sweep (``meta["adaptive_sweep"]``) gives the grid's joints and a scattered model.
        Frames are reduced pose by pose, so the store is never held in memory.
        """
        from tqdm import tqdm

        params = params or DetectionParams()
        if channel is not None and hasattr(store, "recorded_channel"):
            store.recorded_channel(channel)   # a channel not recorded: named before any work
        meta = dict(store.meta)
        grid = GridSpec.from_dict(meta["grid"]) if meta.get("grid") else None
        joints = grid.joints if grid is not None else tuple(joint_indices)
        if meta.get("adaptive_sweep") and grid is not None:
            grid = None                  # an adaptive sweep stores some of the grid's nodes: scattered
        total = grid.n_poses if grid is not None else None
        rows = []
        poses = store.poses() if channel is None else store.poses(channel)
        desc = "building reference model" + ("" if channel is None else f" (channel {channel})")
        for pose_index, q, hists in tqdm(poses, total=total, disable=not progress,
                                         desc=desc, unit="pose"):
            hists = np.asarray(hists)
            mean, var, scale = pose_statistics(hists, params)
            q = np.asarray(q, dtype=np.float64)
            rows.append((int(pose_index), q, mean, var, scale, len(hists),
                         hists.astype(np.float64).mean(axis=0)))
        if not rows:
            raise ConfigError("the capture store holds no poses", "run a sweep first")
        rows.sort(key=lambda r: r[0])
        Q = np.stack([r[1] for r in rows])
        Jsel, _ = as_joint_states(Q, joints, name="store q")
        M = np.stack([r[2] for r in rows])
        V = np.stack([r[3] for r in rows])
        scale = float(np.median(np.concatenate([r[4] for r in rows])))
        n_frames = np.array([r[5] for r in rows])
        metadata = {k: meta[k] for k in ("sensor_id", "boot_counter", "firmware_version",
                                         "protocol_version", "n_frames", "grid") if k in meta}
        metadata["store_meta"] = meta
        metadata["first_pose_q"] = rows[0][1].tolist()
        detection = getattr(store, "detection_channel", meta.get("channel"))
        if channel is not None or detection is not None:
            metadata["channel"] = int(channel if channel is not None else detection)
        return cls._assemble(Jsel, M, V, joints, params, rows[0][6], Jsel[0], scale, n_frames,
                             grid, metadata)

    @classmethod
    def _assemble(cls, J, M, V, joints, params, m1, j1, scale, n_frames, grid, metadata):
        if isinstance(grid, dict):
            grid = GridSpec.from_dict(grid)
        if grid is None:
            grid = GridSpec.infer(J, joints)
        if grid is not None:
            if grid.n_poses != len(J):
                raise ConfigError(f"the grid has {grid.n_poses} nodes but there are {len(J)} poses",
                                  "every grid node needs exactly one pose (or pass grid=None)")
            flat = grid.node_index(J)
            if len(np.unique(flat)) != len(flat):
                raise ConfigError("two poses fall on the same grid node", "check the sweep spec")
            order = np.argsort(flat)
            J, M, V, n_frames = grid.nodes(), M[order], V[order], n_frames[order]
        meta = dict(metadata)
        meta.setdefault("grid", grid.to_dict() if grid is not None else None)
        return cls(J=J, M=M, V=V, joint_indices=joints, bins=params.window, m1_raw=m1, j1=j1,
                   preprocessing={"preprocess": bool(params.preprocess),
                                  "kde_sigma": float(params.kde_sigma)},
                   scale_counts=scale, n_frames=n_frames, grid=grid, metadata=meta)

    # ----------------------------------------------------------------- queries
    @property
    def default_method(self) -> str:
        return "kuhn" if self.grid is not None else "delaunay"

    def interpolator(self, method: str = "auto"):
        """The (cached) interpolator: "auto", "kuhn", "delaunay" or "nearest"."""
        method = self.default_method if method == "auto" else method
        if method not in self._interpolators:
            if method == "kuhn":
                if self.grid is None:
                    raise ConfigError("Kuhn interpolation needs a regular grid; this model is scattered",
                                      "use interpolation='delaunay' or 'nearest'")
                self._interpolators[method] = KuhnInterpolator(self.grid)
            elif method == "delaunay":
                self._interpolators[method] = DelaunayInterpolator(self.J)
            elif method == "nearest":
                self._interpolators[method] = NearestInterpolator(self.J, self.grid)
            else:
                raise ConfigError(f"unknown interpolation {method!r}", "use kuhn, delaunay or nearest")
        return self._interpolators[method]

    def expected(self, q, method: str = "auto") -> tuple[np.ndarray, np.ndarray]:
        """Expected per-bin mean and variance (over ``bins``) at joint state(s) q.

        Parameters
        ----------
        q : (6,), (n,), (N, 6) or (N, n) joint angles, rad.

        Returns
        -------
        (mu, var) : each (w,) for one q or (N, w) for many; var is the interpolated V (not √V).

        Raises
        ------
        OutOfRangeError
            If any q lies outside the sampled range (never extrapolated).
        """
        Q, single = as_joint_states(q, self.joint_indices)
        vertices, weights, inside = self.interpolator(method).locate(Q)
        if not inside.all():
            bad = np.flatnonzero(~inside)
            raise OutOfRangeError(f"joint state(s) at rows {bad[:5].tolist()} (e.g. {Q[bad[0]].tolist()} rad) "
                                  f"lie outside the sampled range of joints {list(self.joint_indices)}",
                                  "extend the reference sweep, or keep the robot inside it")
        mu, var = blend(self.M, vertices, weights), blend(self.V, vertices, weights)
        return (mu[0], var[0]) if single else (mu, var)

    def subsample(self, k: int) -> ReferenceModel:
        """A coarser grid model with every k-th node per joint (k = 1 returns an equal copy)."""
        if self.grid is None:
            raise ConfigError("only grid models can be subsampled per joint")
        coarse, flat = self.grid.subsample(k)
        meta = dict(self.metadata, grid=coarse.to_dict(), subsampled_from=self.grid.to_dict())
        return ReferenceModel(J=self.J[flat], M=self.M[flat], V=self.V[flat],
                              joint_indices=self.joint_indices, bins=self.bins, m1_raw=self.m1_raw,
                              j1=self.j1, preprocessing=dict(self.preprocessing),
                              scale_counts=self.scale_counts, n_frames=self.n_frames[flat],
                              grid=coarse, metadata=meta)

    # ----------------------------------------------------------------- storage
    def save(self, path) -> Path:
        """Write the model as a versioned ``.npz`` (arrays + a JSON metadata string; no pickle)."""
        path = Path(path)
        header = {"format": _FORMAT_NAME, "format_version": MODEL_FORMAT_VERSION,
                  "joint_indices": list(self.joint_indices), "bins": list(self.bins),
                  "preprocessing": self.preprocessing, "scale_counts": self.scale_counts,
                  "grid": self.grid.to_dict() if self.grid is not None else None,
                  "metadata": self.metadata}
        from tofprox.atomic import save_npz  # atomic: a full disk keeps the old model

        return save_npz(path, J=self.J, M=self.M, V=self.V, m1_raw=self.m1_raw, j1=self.j1,
                        n_frames=self.n_frames, header=np.array(json.dumps(header)))

    @classmethod
    def load(cls, path) -> ReferenceModel:
        """Read a model written by :meth:`save`.

        Raises
        ------
        ConfigError
            If the file is missing, not a tofprox model, or of another format version.
        """
        from tofprox.atomic import load_npz

        path = Path(path)
        arrays = load_npz(path, "reference model",
                          "give the .npz written by 'tofprox build-model', or rebuild it")
        try:
            header = json.loads(str(arrays.pop("header")))
        except (KeyError, json.JSONDecodeError) as exc:
            raise ConfigError(f"{path}: no valid model header ({exc})") from exc
        if not isinstance(header, dict) or header.get("format") != _FORMAT_NAME:
            raise ConfigError(f"{path} is not a tofprox reference model")
        if header.get("format_version") != MODEL_FORMAT_VERSION:
            raise ConfigError(f"{path}: model format version {header.get('format_version')}, "
                              f"this tofprox reads version {MODEL_FORMAT_VERSION}",
                              "rebuild the model from its capture store")
        grid = GridSpec.from_dict(header["grid"]) if header["grid"] else None
        return cls(J=arrays["J"], M=arrays["M"], V=arrays["V"], joint_indices=header["joint_indices"],
                   bins=tuple(header["bins"]), m1_raw=arrays["m1_raw"], j1=arrays["j1"],
                   preprocessing=header["preprocessing"], scale_counts=header["scale_counts"],
                   n_frames=arrays["n_frames"], grid=grid, metadata=header["metadata"])
