# SPDX-License-Identifier: MIT
"""Adaptive reference sweep: a coarse grid first, then poses where the model predicts worst.

The candidates are the nodes of the configured (fine) grid, so every pose an adaptive sweep
stores is a node of the uniform sweep it replaces and the store, the envelope guard, resume and
progress are the uniform sweep's (:func:`tofprox.sweep.run_sweep`):

1. round 0: every ``coarse_every``-th node per joint, plus the last node of each joint (so the
   coarse set spans the whole range and no query inside the grid is out of range);
2. after each round, every stored pose's mean and variance over the detection bins is computed
   and its leave-one-out error E (:mod:`tofprox.method._loo`, with the interpolant tofprox's
   detector chooses per node, :mod:`tofprox.method._expected`: the error it folds into its
   variance) is found. What makes a false positive (or, folded into the variance, costs
   sensitivity) is that error *relative to the bin's noise*, so each node's error is
   ``e = sum_bins E / max(V, floor)`` (the detector's variance floor): a squared error of 100
   counts² is nothing on the robot's 10⁴-count peak and everything in an empty bin. Each
   unsampled candidate scores the error predicted at it, ``g(w) * blend(e)`` (0 at the nodes,
   largest mid-simplex);
3. the ``batch`` best candidates, at most one per simplex of the current triangulation, are the
   next round, visited in serpentine order; until ``budget`` poses are stored or no candidate
   scores above 0.

Every round is written to the store's metadata (``meta["adaptive"]["rounds"]``) before its first
motion, so a killed sweep resumes the same round with ``--resume`` and then continues; since a
round depends only on the poses stored before it, the resumed sweep visits the same poses.
The whole fine grid is checked against the envelope before any motion.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from tofprox.errors import ConfigError
from tofprox.sweep import SweepPlan, check_plan, run_sweep

__all__ = ["AdaptiveSettings", "coarse_nodes", "next_round", "plan_rounds", "run_adaptive_sweep"]


@dataclass(frozen=True)
class AdaptiveSettings:
    """Attributes: ``coarse_every`` (fine-grid nodes per coarse step, per joint), ``budget``
    (poses in all), ``batch`` (poses per refinement round)."""

    coarse_every: int = 3
    budget: int = 230
    batch: int = 16

    def __post_init__(self) -> None:
        if self.coarse_every < 1 or self.budget < 1 or self.batch < 1:
            raise ConfigError("adaptive sweep: coarse_every, budget and batch must be >= 1")


def coarse_nodes(count: tuple[int, ...], every: int) -> list[int]:
    """Flat indices (C order) of the coarse grid: every ``every``-th node per axis, plus the last."""
    axes = [np.unique(np.append(np.arange(0, c, every), c - 1)) for c in count]
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=0).reshape(len(count), -1)
    return sorted(int(i) for i in np.ravel_multi_index(tuple(mesh), count))


def next_round(nodes: np.ndarray, sampled: list[int], stats: dict[int, tuple], n: int,
               levels: int = 128, var_floor: float = 0.0) -> list[int]:
    """The next ``n`` candidates (flat fine-grid indices) by predicted interpolation error.

    Parameters
    ----------
    nodes : (P_fine, d) joint values of every fine-grid node, rad.
    sampled : flat indices already stored.
    stats : {index: (mean (b,), var (b,), n_frames)} over the detection bins of each stored pose.
    var_floor : the detector's variance floor in the units of ``var`` (keeps bins of zero
        variance from dividing by zero; :func:`variance_floor`).
    """
    from scipy.spatial import Delaunay

    from tofprox.method._expected import ExpectedTable
    from tofprox.method._loo import error_weight

    idx = np.array(sorted(sampled))
    J = nodes[idx]
    M = np.stack([stats[i][0] for i in idx])
    V = np.stack([stats[i][1] for i in idx])
    F = np.array([stats[i][2] for i in idx])
    E = ExpectedTable(M, V, F, J, None, displacement=True, interpolation_variance=True,
                      levels=levels).loo_error
    e_node = (E / np.maximum(V, max(var_floor, np.finfo(float).tiny))).sum(axis=1)
    todo = np.setdiff1d(np.arange(len(nodes)), idx)
    if not len(todo):
        return []
    tri = Delaunay(J, qhull_options="QJ")
    simplex = tri.find_simplex(nodes[todo])
    ok = simplex >= 0
    todo, simplex = todo[ok], simplex[ok]
    T = tri.transform[simplex]
    b = np.einsum("nij,nj->ni", T[:, :-1, :], nodes[todo] - T[:, -1, :])
    w = np.clip(np.concatenate([b, 1.0 - b.sum(axis=1, keepdims=True)], axis=1), 0.0, None)
    w /= w.sum(axis=1, keepdims=True)
    score = error_weight(w) * (w * e_node[tri.simplices[simplex]]).sum(axis=1)
    order = np.lexsort((todo, -score))                  # best first, ties by index (deterministic)
    chosen, used = [], set()
    for k in order:
        if not score[k] > 0 or len(chosen) == n:
            break
        if int(simplex[k]) in used:
            continue
        used.add(int(simplex[k]))
        chosen.append(int(todo[k]))
    return sorted(chosen)


def variance_floor(params, scale_counts: float) -> float:
    """The detector's variance floor in model units (``floor_counts² / scale²``, as
    :class:`tofprox.method.ReferenceModel` and the detectors convert it)."""
    return float(params.variance_floor_counts2) / (scale_counts * scale_counts)


def plan_rounds(nodes: np.ndarray, count: tuple[int, ...], adaptive: AdaptiveSettings,
                stats_of, var_floor: float) -> list[list[int]]:
    """Every round of an adaptive sweep whose poses' statistics are known in advance.

    ``stats_of(i)`` gives ``(mean, var, n_frames)`` of fine-grid node ``i`` over the detection
    bins. The rounds are the ones :func:`run_adaptive_sweep` visits when its poses give those
    statistics: the evaluation and tools plan on an already rendered full-grid sweep with this
    (and the test checks the two agree on a simulated sweep).
    """
    budget = min(adaptive.budget, len(nodes))
    rounds = [coarse_nodes(count, adaptive.coarse_every)]
    done = list(rounds[0])
    while len(done) < budget:
        new = next_round(nodes, sorted(done), {i: stats_of(i) for i in done},
                         min(adaptive.batch, budget - len(done)), var_floor=var_floor)
        if not new:
            break
        rounds.append(new)
        done += new
    return rounds


def _pose_stats(store, params, coarse: list[int]) -> tuple[dict[int, tuple], float]:
    """``({pose_index: (mean, var, n_frames)} over the detection bins, variance floor)``; the
    floor's count scale is the median L1 norm of the ``coarse`` round's frames, so every round
    (and a resumed sweep) uses the same floor."""
    from tofprox.method._model import pose_statistics

    w0 = params.window[0]
    t0, t1 = params.detection_bins
    out, scales = {}, []
    for pose_index, _q, hists in store.poses():
        mean, var, scale = pose_statistics(np.asarray(hists), params)
        out[int(pose_index)] = (mean[t0 - w0:t1 - w0 + 1], var[t0 - w0:t1 - w0 + 1], len(hists))
        if int(pose_index) in coarse:
            scales.append(scale)
    return out, variance_floor(params, float(np.median(np.concatenate(scales))))


def run_adaptive_sweep(plan: SweepPlan, robot, sensor, store, clock, adaptive: AdaptiveSettings,
                       progress: bool = True, latency_s: float = 0.0, params=None) -> int:
    """Run (or resume) an adaptive sweep over the candidates ``plan.grid``; returns poses captured.

    ``params`` (DetectionParams) fixes the preprocessing and detection bins of the error
    estimate (default: the paper's).
    """
    from tofprox.method._params import DetectionParams

    params = params or DetectionParams()
    grid = plan.grid
    check_plan(plan, robot.joint_state().q)                 # the whole candidate grid, before motion
    rank = {i: r for r, i in enumerate(plan.order)}        # serpentine position: short moves
    nodes = np.stack([grid.q_of(i)[list(grid.joints)] for i in range(grid.n_poses)])
    state = dict(store.meta.get("adaptive") or {})
    if state and {k: state.get(k) for k in asdict(adaptive)} != asdict(adaptive):
        raise ConfigError(f"--resume: the adaptive settings differ from the stored sweep's "
                          f"({ {k: state.get(k) for k in asdict(adaptive)} })",
                          "resume with the same --budget / settings")
    rounds: list[list[int]] = [list(r) for r in state.get("rounds", [])]
    budget = min(adaptive.budget, grid.n_poses)
    captured = 0
    while True:
        if not rounds or set(rounds[-1]) <= store.completed():
            done = store.completed()
            if rounds and len(done) >= budget:
                break
            if not rounds:
                new = coarse_nodes(grid.count, adaptive.coarse_every)
            else:
                stats, floor = _pose_stats(store, params, set(rounds[0]))
                new = next_round(nodes, sorted(done), stats, min(adaptive.batch, budget - len(done)),
                                 var_floor=floor)
            if not new:
                break
            rounds.append(new)
            store.set_meta("adaptive", dict(asdict(adaptive), rounds=rounds))
        sub = SweepPlan(grid, plan.envelope, plan.settings, sorted(rounds[-1], key=rank.__getitem__))
        captured += run_sweep(sub, robot, sensor, store, clock, progress=progress,
                              latency_s=latency_s, total=max(budget, len(rounds[0])))
    return captured
