#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Print the distance-step figures on the UW planar set (ambient removal -> peak -> distance):
the centre zone's maps per peak estimator, then each zone's own map (tofprox's per-zone maps).

Usage: .venv/bin/python tools/planar_distance_report.py [PATH_TO_distance_data.json]
"""

import sys

from tofprox.method import format_planar_report, format_zone_map_report, planar_distance_report, zone_map_report


def main(argv: list[str]) -> int:
    path = argv[1] if len(argv) > 1 else None
    print(format_planar_report(planar_distance_report(path)))
    print()
    print(format_zone_map_report(zone_map_report(path)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
