# SPDX-License-Identifier: MIT
"""One module per ``tofprox`` subcommand; see :mod:`tofprox.cli`."""
