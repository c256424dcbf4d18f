# SPDX-License-Identifier: MIT
"""Allow ``python -m tofprox``."""

from tofprox.cli import main

raise SystemExit(main())
