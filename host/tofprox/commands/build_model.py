# SPDX-License-Identifier: MIT
"""``tofprox build-model``: capture store → reference model (J, M, V + metadata)."""

from __future__ import annotations

import argparse
from pathlib import Path

from tofprox.commands._common import Settings, add_config_arg, eprint, load_config
from tofprox.commands._values import channel_list

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "build-model", help="build the reference model (J, M, V) from a sweep's capture store",
        description="Read a capture store written by 'tofprox sweep' and write the reference "
                    "model: per pose the mean M and variance V of the preprocessed histograms, "
                    "the sampled joints J, the raw mean of the first pose (for calibration) and "
                    "the sweep's metadata (sensor id, versions, grid). A sweep of several "
                    "channels gives a model per channel: the detection channel's at --out, "
                    "every other one at OUT.zones/channel-C.npz (what 'live --zones' and "
                    "'calibrate' use).")
    p.add_argument("store", nargs="?", type=Path,
                   help="capture store (.sqlite) [model.store], else the sweep's [sweep].out")
    p.add_argument("-o", "--out", type=Path,
                   help="output model file (.npz) [model.out], else [live].model, else STORE "
                        "with .npz")
    p.add_argument("--channels", type=channel_list, metavar="LIST",
                   help="channels to build models of: 'all' (zones 1..9), '5', '1,2,5' "
                        "(default: every channel the sweep recorded)")
    add_config_arg(p)
    p.set_defaults(func=run)


def _check_complete(store, store_path: Path, n: int) -> None:
    """Refuse an unfinished sweep: a grid sweep needs every grid pose, an adaptive one
    (``--adaptive``) its budget's poses with its last planned round captured."""
    from tofprox.errors import ConfigError

    grid_n = 1
    for c in store.meta["grid"]["count"]:
        grid_n *= int(c)
    fix = "complete it with 'tofprox sweep --config ... --resume'"
    if store.meta.get("adaptive_sweep"):
        state = store.meta.get("adaptive") or {}
        want = min(int(state.get("budget", grid_n)), grid_n)
        rounds = state.get("rounds") or [[]]
        if n < want or not set(rounds[-1]) <= store.completed():
            raise ConfigError(f"{store_path} holds {n} of the adaptive sweep's {want} poses: "
                              "the sweep is incomplete", fix + " --adaptive")
        return
    if n < grid_n:
        missing = sorted(set(range(grid_n)) - store.completed())
        raise ConfigError(f"{store_path} holds {n} of {grid_n} poses: the sweep is "
                          f"incomplete (missing pose {missing[0]}"
                          + (f" and {len(missing) - 1} more)" if len(missing) > 1 else ")"), fix)


def run(args: argparse.Namespace) -> int:
    from tofprox.errors import ConfigError
    from tofprox.method import ReferenceModel
    from tofprox.store import CaptureStore
    from tofprox.zone_models import ZONES, zone_model_path

    s = Settings(args, load_config(args.config))
    store_path = s.get("model.store", flag="store") or s.get("sweep.out")
    if store_path is None:
        raise ConfigError("no capture store given",
                          "pass it: 'tofprox build-model reference.sqlite -o reference.npz', or "
                          "use the sweep's config (--config FILE with [sweep].out)")
    store_path = Path(store_path)
    out = Path(s.get("model.out", flag="out") or s.get("live.model")
               or store_path.with_suffix(".npz"))
    with CaptureStore(store_path, readonly=True) as store:
        n = len(store)
        _check_complete(store, store_path, n)
        wanted = args.channels or [c for c in store.channels
                                   if c in ZONES or c == store.detection_channel]
        for c in wanted:
            store.recorded_channel(c)   # refuses a channel the sweep did not record, by name
        main = store.detection_channel if store.detection_channel in wanted else wanted[0]
        outs = {main: out} | {c: zone_model_path(out, c) for c in wanted if c != main}
        for path in outs.values():
            if path.exists() and s.get("model.out", flag="out") is None:
                raise ConfigError(f"{path} already exists (a model someone may need)",
                                  "pass -o NEW.npz, or delete the old model first")
        for c, path in outs.items():
            model = ReferenceModel.from_store(store, channel=c)
            if path != out:
                path.parent.mkdir(exist_ok=True)   # MODEL.zones/ beside the model
            model.save(path)
            eprint(f"model: channel {c}, {n} poses from {store_path} → {path}")
    return 0
