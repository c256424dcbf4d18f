# SPDX-License-Identifier: MIT
"""The CLI entry point itself."""

import subprocess
import sys

from tofprox import __version__
from tofprox.cli import main


def test_help_lists_usage(capsys):
    assert main([]) == 2
    assert "usage: tofprox" in capsys.readouterr().out


def test_version_via_module():
    out = subprocess.run([sys.executable, "-m", "tofprox", "--version"], capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == f"tofprox {__version__}"
