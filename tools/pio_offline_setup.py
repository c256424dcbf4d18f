#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Prepare a project-local PlatformIO core (``.pio-core``) that builds ``platformio.ini`` with no
registry access (toolchain.md §3).

1. Writes the ``platformio/tool-scons`` package from the PyPI SCons in this venv (PlatformIO runs
   ``scons.py`` with the venv's Python).
2. Installs the local dev-platforms ``tools/pio-avr-debian`` and ``tools/pio-native`` under the
   registry names ``atmelavr`` and ``native``, so the unchanged ``platform = atmelavr`` /
   ``platform = native`` lines of platformio.ini resolve locally.

Afterwards, with ``PLATFORMIO_CORE_DIR=.pio-core`` (this script prints the line to export):
``pio run -e promicro`` builds the board firmware offline. A normal PlatformIO install (no
PLATFORMIO_CORE_DIR) keeps using the real registry platforms, so ``pio run -t upload`` works
for users with internet.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

__all__ = ["core_dir", "write_tool_scons", "install_platform", "main"]

ROOT = Path(__file__).resolve().parent.parent
PLATFORMS = {"atmelavr": ROOT / "tools" / "pio-avr-debian", "native": ROOT / "tools" / "pio-native"}


def core_dir() -> Path:
    """The PlatformIO core dir to prepare: $PLATFORMIO_CORE_DIR or <repo>/.pio-core."""
    return Path(os.environ.get("PLATFORMIO_CORE_DIR", ROOT / ".pio-core")).resolve()


def _scons_requirement() -> str:
    from platformio.dependencies import get_core_dependencies

    spec = get_core_dependencies()["tool-scons"]  # e.g. "~4.41101.0"
    return spec.lstrip("~^=<> ")


def write_tool_scons(core: Path) -> Path:
    """Write packages/tool-scons (owner platformio) backed by the venv's PyPI SCons."""
    try:
        import SCons  # noqa: F401
    except ImportError:
        raise SystemExit("SCons is not installed in this Python: pip install 'scons==4.11.1' "
                         "(bash tools/setup.sh --system does it)") from None
    version = _scons_requirement()
    pkg = core / "packages" / "tool-scons"
    pkg.mkdir(parents=True, exist_ok=True)
    (pkg / "scons.py").write_text(
        "# SPDX-License-Identifier: MIT\n"
        "# Launcher written by tools/pio_offline_setup.py: the PyPI SCons of this Python.\n"
        "import sys\nfrom SCons.Script.Main import main\nsys.exit(main())\n")
    (pkg / "package.json").write_text(json.dumps({"name": "tool-scons", "version": version}, indent=2))
    # owner must be "platformio", else pio still asks the registry (toolchain.md §3.2)
    (pkg / ".piopm").write_text(json.dumps({
        "type": "tool", "name": "tool-scons", "version": version,
        "spec": {"owner": "platformio", "id": None, "name": "tool-scons", "requirements": None, "uri": None},
    }, indent=2))
    return pkg


def _pio(args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess:
    pio = shutil.which("pio", path=str(Path(sys.executable).parent)) or shutil.which("pio")
    if not pio:
        raise SystemExit("pio not found: pip install 'platformio==6.2.0' (bash tools/setup.sh --system)")
    return subprocess.run([pio, *args], env=env, capture_output=True, text=True)


def install_platform(name: str, src: Path, env: dict[str, str]) -> None:
    """(Re)install a local platform folder under its registry name."""
    _pio(["pkg", "uninstall", "-g", "-p", name], env)  # absent on a fresh core: fine
    res = _pio(["pkg", "install", "-g", "-p", f"file://{src}"], env)
    if res.returncode != 0:
        raise SystemExit(f"installing local platform {src} failed:\n{res.stdout}\n{res.stderr}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.parse_args(argv)
    core = core_dir()
    env = dict(os.environ, PLATFORMIO_CORE_DIR=str(core), PLATFORMIO_SETTING_ENABLE_TELEMETRY="no")
    pkg = write_tool_scons(core)
    print(f"tool-scons: {pkg}")
    for name, src in PLATFORMS.items():
        install_platform(name, src, env)
        print(f"platform {name}: {src.relative_to(ROOT)} installed into {core}")
    print(f"ready: export PLATFORMIO_CORE_DIR={core} PLATFORMIO_SETTING_ENABLE_TELEMETRY=no")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
