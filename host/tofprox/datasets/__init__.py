# SPDX-License-Identifier: MIT
"""Readers for recorded TMF8820 captures from other groups' formats."""

from tofprox.datasets.uw_json import UWCaptures, load_uw_json, shared_external_dir

__all__ = ["UWCaptures", "load_uw_json", "shared_external_dir"]
