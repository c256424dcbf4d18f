# SPDX-License-Identifier: MIT
"""``tofprox sweep``: robot + sensor + grid → capture store (crash-safe, resumable)."""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import time
from pathlib import Path

from tofprox.commands._common import (Settings, add_config_arg, envelope_from, eprint, grid_from,
                                      load_config, sensor_config, sim_options,
                                      sweep_settings_from)
from tofprox.commands._values import channel_list, nonneg_int, positive_int
from tofprox.errors import ConfigError, RobotError

__all__ = ["register", "run_from_settings", "resume_command"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep", help="capture the reference sweep (grid of joint poses) into a capture store",
        description="Move the robot over a grid of joint poses in serpentine order (speed and "
                    "acceleration capped, every target checked against the envelope before any "
                    "motion), wait a settle time at each pose, take N frames and store them "
                    "(SQLite, one transaction per pose): one histogram of every recorded channel "
                    "per frame, by default all nine zones (--channels), so one sweep gives a "
                    "model per zone. A killed or interrupted sweep loses at "
                    "most the pose in progress; rerun with --resume to continue it. "
                    "The preset 'sweep' (--config sweep) holds the paper's grid (2,304 poses, ~10 h); "
                    "Ctrl-C stops after discarding the pose in progress and prints the --resume "
                    "command.")
    add_config_arg(p)
    p.add_argument("--robot", help="'ur:HOST' or 'sim' [robot].spec")
    p.add_argument("--sensor", "--port", dest="sensor",
                   help="serial port, pyserial URL or 'sim' [sensor].spec")
    p.add_argument("-o", "--out", type=Path, help="capture store to write (.sqlite) [sweep.out]")
    p.add_argument("--n-frames", type=positive_int, help="frames per pose [sweep.n_frames] (50)")
    p.add_argument("--channel", type=int, help="detection channel 1..9 [sensor.channel] (5)")
    p.add_argument("--channels", type=channel_list, metavar="LIST",
                   help="channels recorded per pose: 'all' (the nine zones 1..9), '5' (one "
                        "zone, as the paper; ~20%% faster on the board), '1,2,5' or '1-9'; the "
                        "detection channel must be one of them [sweep.channels] (all)")
    p.add_argument("--dry-run", action="store_true",
                   help="print the plan, its duration estimate and the envelope; move nothing")
    p.add_argument("--resume", action="store_true",
                   help="continue the sweep in --out (skips the poses already stored)")
    p.add_argument("--adaptive", action="store_true",
                   help="adaptive sweep: a coarse grid (every 3rd node per joint, plus the last), "
                        "then rounds of poses where the leave-one-out prediction error is highest, "
                        "until --budget poses; candidates are the [grid] nodes")
    p.add_argument("--budget", type=positive_int,
                   help="poses of an --adaptive sweep [sweep.adaptive_budget] (230)")
    p.add_argument("--seed", type=nonneg_int, help="simulator seed [sim.seed] (0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    return run_from_settings(Settings(args, load_config(args.config)))


def resume_command(s: Settings, out: Path) -> str:
    """The exact command line that continues this sweep (flags as given, plus --resume)."""
    import shlex

    a = s.args
    argv = ["tofprox", "sweep"]
    if getattr(a, "config", None) is not None:
        argv += ["--config", str(a.config)]
    for flag, dest in (("--robot", "robot"), ("--sensor", "sensor"), ("--n-frames", "n_frames"),
                       ("--channel", "channel"), ("--channels", "channels"), ("--seed", "seed")):
        value = getattr(a, dest, None)
        if value is not None:
            argv += [flag, ",".join(map(str, value)) if isinstance(value, list) else str(value)]
    if getattr(a, "adaptive", False):
        argv += ["--adaptive"]
        if getattr(a, "budget", None) is not None:
            argv += ["--budget", str(a.budget)]
    argv += ["--out", str(out), "--resume"]
    return shlex.join(argv)


def _check_resume(store, meta: dict) -> None:
    old = store.meta
    for key in ("grid", "n_frames", "channel", "channels", "sensor_config", "sensor_id",
                "adaptive_sweep"):
        stored = list(store.channels) if key == "channels" else old.get(key)
        if stored != meta.get(key):
            hint = ("resume with the same config and sensor, or start a new --out"
                    if key != "channels" else
                    f"resume with --channels {','.join(map(str, stored or []))} (or "
                    "[sweep].channels) as the store was swept, or start a new --out")
            raise ConfigError(
                f"--resume: {key} differs from the sweep in {store.path} "
                f"(stored {stored!r}, now {meta.get(key)!r})", hint)


def _print_estimate(plan, robot, done: set[int], budget: int | None = None) -> None:
    """The duration estimate, with moves slowed by the controller's speed slider if it has one.

    ``budget``: an adaptive sweep's pose budget; its poses are not known in advance, so the
    estimate is the grid's remaining time scaled to the budget's remaining poses."""
    fraction = 1.0
    if hasattr(robot, "speed_fraction"):
        fraction = float(robot.speed_fraction())
        if fraction <= 0:
            raise RobotError("the UR reports speed 0 % (speed slider at zero, or paused)",
                             "raise the speed slider on the teach pendant, then rerun")
    todo = plan.grid.n_poses - len(done)
    est = plan.estimate_s(robot.joint_state().q, skip=done, speed_fraction=fraction)
    if budget is not None and todo:
        left = max(min(budget, plan.grid.n_poses) - len(done), 0)
        est, todo = est * left / todo, left
    slow = f" (moves at {fraction:.0%} speed: the pendant's speed slider)" if fraction < 1 else ""
    eprint(f"sweep: {todo} poses to do, estimated {est:.0f} s{slow}")


def run_from_settings(s: Settings) -> int:
    """Run (or dry-run) a sweep described by ``s``; returns the exit code."""
    from tofprox import __version__
    from tofprox.backends import open_backends
    from tofprox.store import CaptureStore
    from tofprox.sweep import check_plan, make_plan, run_sweep

    grid, envelope = grid_from(s), envelope_from(s)
    settings = sweep_settings_from(s)
    plan = make_plan(grid, envelope, settings)
    out = Path(s.get("sweep.out", flag="out", required=not getattr(s.args, "dry_run", False))
               or "reference.sqlite")
    resume = bool(getattr(s.args, "resume", False))
    done: set[int] = set()
    if resume and out.exists():
        with CaptureStore(out, readonly=True) as st:
            done = st.intact()  # damaged poses are captured again
    adaptive = None
    if getattr(s.args, "budget", None) is not None and not getattr(s.args, "adaptive", False):
        raise ConfigError("--budget is the pose budget of an adaptive sweep", "add --adaptive")
    if getattr(s.args, "adaptive", False):
        from tofprox.sweep_adaptive import AdaptiveSettings
        adaptive = AdaptiveSettings(budget=int(s.get("sweep.adaptive_budget", 230, flag="budget")))
    if getattr(s.args, "dry_run", False):
        print(plan.describe(skip=done))
        if adaptive is not None:
            print(f"adaptive: at most {adaptive.budget} of these {grid.n_poses} poses (coarse grid "
                  f"every {adaptive.coarse_every} nodes, then rounds of {adaptive.batch})")
        check_plan(plan)
        print("envelope check: every target is inside the envelope")
        return 0
    check_plan(plan)  # refuse before connecting to anything
    robot_spec = s.get("robot.spec", flag="robot", required=True)
    sensor_spec = s.get("sensor.spec", flag="sensor", required=True)
    if not resume and out.exists():
        raise ConfigError(f"{out} already exists", "pass --resume to continue it, or another -o")
    if resume and not out.exists():
        raise ConfigError(f"--resume: {out} does not exist", "start the sweep without --resume")
    cfg = sensor_config(s, settings.recorded)
    with open_backends(robot_spec, sensor_spec, envelope=envelope,
                       **sim_options(s),
                       connect_timeout_s=float(s.get("robot.connect_timeout_s", 5.0))) as b:
        info = b.sensor.hello()
        b.sensor.configure(cfg)
        meta = {"grid": grid.to_meta(), "sensor_id": int(info.sensor_serial),
                "boot_counter": int(info.boot_counter),
                "firmware_version": info.firmware_version,
                "protocol_version": info.protocol_version, "schema_hash": int(info.schema_hash),
                "board": info.board, "sensor_app_version": info.sensor_app_version,
                "n_frames": settings.n_frames, "channel": settings.channel,
                "channels": list(settings.recorded),
                "sensor_config": dataclasses.asdict(cfg), "envelope": envelope.to_meta(),
                "sweep_settings": dataclasses.asdict(settings), "robot": robot_spec,
                "sensor": sensor_spec, "tofprox_version": __version__,
                "adaptive_sweep": adaptive is not None,
                "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
        if resume:
            store = CaptureStore(out)
            _check_resume(store, meta)
            for problem in store.repair():
                eprint(f"resume: removed {problem} — it will be captured again")
            eprint(f"resuming {out}: {len(store)} of {grid.n_poses} poses already stored")
            boots = store.boot_counters()
            if boots and info.boot_counter not in boots:
                eprint(f"warning: the sensor was power-cycled since the stored poses were "
                       f"captured (boot {info.boot_counter}, stored {boots}); its histogram "
                       "bias differs between power cycles, so the new poses carry a different "
                       "bias (recorded per pose). For the cleanest model, sweep in one boot.")
        else:
            store = CaptureStore.create(out, meta)
        with store:
            _print_estimate(plan, b.robot, store.completed(),
                            adaptive.budget if adaptive is not None else None)
            t0 = time.monotonic()
            sim_t0 = b.clock.now()
            latency = b.transport_latency_s(cfg.i2c_khz, settings.recorded[0])
            show = not getattr(s.args, "no_progress", False)
            try:
                if adaptive is not None:
                    from tofprox.sweep_adaptive import run_adaptive_sweep
                    n = run_adaptive_sweep(plan, b.robot, b.sensor, store, b.clock, adaptive,
                                           progress=show, latency_s=latency)
                else:
                    n = run_sweep(plan, b.robot, b.sensor, store, b.clock, progress=show,
                                  latency_s=latency)
            except KeyboardInterrupt:
                target = adaptive.budget if adaptive is not None else grid.n_poses
                eprint(f"sweep: interrupted; {len(store)} of {target} poses are stored in "
                       f"{out} (the pose in progress was discarded). Continue with:\n  "
                       + resume_command(s, out))
                raise
            wall = time.monotonic() - t0
            problems = store.verify()
            total = len(store.intact())
        if problems:
            raise ConfigError(f"{out} fails verification after the sweep: {problems[0]}"
                              + (f" and {len(problems) - 1} more" if len(problems) > 1 else ""),
                              "run the same command with --resume to capture those poses again")
        rate = n / wall if wall > 0 else float("inf")
        extra = (f", {b.clock.now() - sim_t0:.0f} s simulated time" if b.simulated else "")
        eprint(f"sweep: captured {n} poses in {wall:.1f} s ({rate:.1f} poses/s{extra}); "
               f"{total} of {grid.n_poses} in {out}")
    return 0
