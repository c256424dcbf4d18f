#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Run every check of the project and print one closing line: ``N passed, N failed, N skipped``.

Each check is an executable in ``tools/check.d/`` (run in name order, from the repository
root, with the venv's bin first on PATH). A check streams its own output and ends with a
line ``CHECK-RESULT passed=N failed=N skipped=N``. A check that exits non-zero without
such a line, or times out, counts as one failure. Run one check by naming it:
``python tools/check.py 20-pytest``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHECK_DIR = ROOT / "tools" / "check.d"
RESULT_RE = re.compile(r"^CHECK-RESULT passed=(\d+) failed=(\d+) skipped=(\d+)\s*$")
TIMEOUT_S = 40 * 60


def run_check(path: Path, env: dict[str, str]) -> tuple[int, int, int]:
    print(f"\n=== check {path.name}", flush=True)
    t0 = time.monotonic()
    result: tuple[int, int, int] | None = None
    proc = subprocess.Popen([str(path)], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, errors="replace")
    assert proc.stdout is not None
    try:
        for line in proc.stdout:
            match = RESULT_RE.match(line)
            if match:
                result = tuple(int(g) for g in match.groups())  # type: ignore[assignment]
            else:
                sys.stdout.write(line)
                sys.stdout.flush()
        rc = proc.wait(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        print(f"=== check {path.name}: TIMEOUT after {TIMEOUT_S} s", flush=True)
        return (0, 1, 0)
    dt = time.monotonic() - t0
    if result is None:
        result = (0, 1, 0) if rc != 0 else (1, 0, 0)
    elif rc != 0 and result[1] == 0:
        result = (result[0], 1, result[2])
    print(f"=== check {path.name}: rc={rc} passed={result[0]} failed={result[1]} "
          f"skipped={result[2]} in {dt:.1f} s", flush=True)
    return result


def main(argv: list[str]) -> int:
    checks = sorted(p for p in CHECK_DIR.iterdir() if p.is_file() and os.access(p, os.X_OK))
    if argv:
        wanted = set(argv)
        checks = [p for p in checks if p.name in wanted]
        missing = wanted - {p.name for p in checks}
        if missing:
            print(f"unknown check(s): {', '.join(sorted(missing))}; "
                  f"available: {', '.join(p.name for p in sorted(CHECK_DIR.iterdir()))}")
            return 2
    env = dict(os.environ)
    venv_bin = ROOT / ".venv" / "bin"
    if venv_bin.is_dir():
        env["PATH"] = f"{venv_bin}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("PYTHONUNBUFFERED", "1")
    totals = [0, 0, 0]
    failed_checks = []
    for path in checks:
        p, f, s = run_check(path, env)
        totals[0] += p
        totals[1] += f
        totals[2] += s
        if f:
            failed_checks.append(path.name)
    if failed_checks:
        print(f"\nfailed checks: {', '.join(failed_checks)}")
    print(f"{totals[0]} passed, {totals[1]} failed, {totals[2]} skipped")
    return 1 if totals[1] or totals[0] == 0 else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
