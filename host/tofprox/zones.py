# SPDX-License-Identifier: MIT
"""The TMF8820's 3x3 zone map as tofprox numbers it (no dependencies, so the method, the
evaluation and the commands import it without importing each other).

Zone ``z`` (0-based, row by row) is histogram channel ``z + 1``; channel 0 is the reference.
"""

__all__ = ["N_ZONES", "CENTRE_ZONE", "ZONES"]

#: Zones of the 3x3 map.
N_ZONES = 9

#: 0-based index of the centre zone (channel 5): the detection zone of the paper's method, and
#: the zone a model that names no channel is taken to be.
CENTRE_ZONE = 4

#: The zones' channels, 1..9.
ZONES = tuple(range(1, N_ZONES + 1))
