# SPDX-License-Identifier: MIT
"""A model per zone from one sweep: where ``build-model`` puts them and how commands find them.

A sweep records several channels (by default the nine zones). ``build-model STORE -o MODEL.npz``
writes the detection channel's model to ``MODEL.npz`` as always, and the model of every other
recorded zone next to it::

    MODEL.npz                              detection channel (e.g. 5)
    MODEL.zones/channel-1.npz ... -9.npz   the other zones
    MODEL.calib/sensor-S/boot-N.npz        calibrations of MODEL.npz (tofprox calibrate)
    MODEL.zones/channel-C.calib/...        calibrations of zone C, from the same frames

``live`` / ``replay --zones`` and ``calibrate`` load them with :func:`load_zone_models`, which
refuses a zone model of another sweep (a stale file) and names the zones there are.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tofprox.errors import ConfigError
from tofprox.model_meta import model_store_meta
from tofprox.zones import ZONES

__all__ = ["ZONES", "zone_model_dir", "zone_model_path", "available_zones", "load_zone_models",
           "model_channel_of"]



def zone_model_dir(model_path: Path) -> Path:
    """``MODEL.zones`` beside ``MODEL.npz``."""
    model_path = Path(model_path)
    return model_path.with_name(model_path.stem + ".zones")


def zone_model_path(model_path: Path, channel: int) -> Path:
    """The file of zone ``channel``'s model that belongs to ``model_path``."""
    return zone_model_dir(model_path) / f"channel-{int(channel)}.npz"


def model_channel_of(model) -> int | None:
    """The channel a model was built from (``metadata["channel"]``, else its sweep's)."""
    own = (getattr(model, "metadata", {}) or {}).get("channel")
    if own is None:
        own = model_store_meta(model).get("channel")
    return None if own is None else int(own)


def available_zones(model_path: Path, model) -> dict[int, Path]:
    """{channel: model file} of every zone with a model: the main model's and ``MODEL.zones``."""
    out: dict[int, Path] = {}
    main = model_channel_of(model)
    if main is not None:
        out[main] = Path(model_path)
    for c in ZONES:
        p = zone_model_path(model_path, c)
        if c not in out and p.is_file():
            out[c] = p
    return dict(sorted(out.items()))


def _same_sweep(main, other) -> bool:
    a, b = model_store_meta(main), model_store_meta(other)
    keys = ("created", "sensor_id", "grid", "boot_counter")
    if any(a.get(k) != b.get(k) for k in keys):
        return False
    qa = (main.metadata or {}).get("first_pose_q")
    qb = (other.metadata or {}).get("first_pose_q")
    return qa is None or qb is None or np.allclose(qa, qb, rtol=0, atol=1e-12)


def load_zone_models(model_path: Path, model, channels=None) -> dict[int, tuple[Path, object]]:
    """{channel: (file, ReferenceModel)} of the zones asked for (None: every zone with a model).

    Raises :class:`ConfigError` naming the zones there are when one asked for has no model, or
    when a zone model was built from another sweep than ``model``.
    """
    from tofprox.method import ReferenceModel

    have = available_zones(model_path, model)
    zones = {c: p for c, p in have.items() if c in ZONES}
    wanted = list(zones) if channels is None else [int(c) for c in channels]
    missing = [c for c in wanted if c not in zones]
    if missing or not wanted:
        raise ConfigError(
            f"no model of zone {', '.join(map(str, missing)) or '1..9'} beside {model_path} "
            f"(zones with a model: {', '.join(map(str, zones)) or 'none'})",
            "sweep those channels ([sweep].channels, default all nine) and run 'tofprox "
            "build-model STORE -o MODEL.npz': it writes every recorded zone's model")
    out: dict[int, tuple[Path, object]] = {}
    for c in wanted:
        path = zones[c]
        m = model if path == Path(model_path) else ReferenceModel.load(path)
        if m is not model and not _same_sweep(model, m):
            raise ConfigError(f"{path} was built from another sweep than {model_path}",
                              "rebuild the models from one store with 'tofprox build-model'")
        out[c] = (path, m)
    return out
