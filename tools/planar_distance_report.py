#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Print the distance-step figures on the UW planar set (ambient removal -> peak -> distance).

Usage: .venv/bin/python tools/planar_distance_report.py [PATH_TO_distance_data.json]
"""

import sys

from tofprox.method import format_planar_report, planar_distance_report


def main(argv: list[str]) -> int:
    path = argv[1] if len(argv) > 1 else None
    print(format_planar_report(planar_distance_report(path)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
