# SPDX-License-Identifier: MIT
"""Zone fields of view and their ray sets.

The 3x3 table is SPAD map 1 from uwgraphics/ProximityPlanarRecovery zone_spec.json
(sensor-model.md §3.1); the project's detection zone is a 7.07° × 7.07° square
(10° diagonal, Ω ≈ 0.0152 sr, §3.2). Angles in rad in the sensor frame: x horizontal,
y vertical, boresight +z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ZoneSpec", "MAP1_ZONES", "DETECTION_ZONE", "ZONE_BLUR_DEG", "zone_rays", "solid_angle"]

#: Standard deviation (degrees) of the zones' angular blur (receiver point-spread function) [G].
#: A real SPAD zone has no hard edge: the sub-millimetre moulded receiver lens (f ≈ 400 µm)
#: spreads a point of the scene over a spot comparable to a SPAD pixel (16.8 µm ≈ 2.4°), so
#: the zone's sensitivity rolls off over roughly one pixel at its border. σ = 1.5° (≈ 0.6 pixel)
#: is a guess within the 1–2° this argument allows; no source measures the TMF8820's PSF.
ZONE_BLUR_DEG = 1.5


@dataclass(frozen=True)
class ZoneSpec:
    """A rectangular zone: centre angles and full widths, rad."""

    cx: float
    cy: float
    width: float
    height: float

    def bounds_tan(self) -> tuple[float, float, float, float]:
        """The zone in tangent-plane coordinates (u = tan θx, v = tan θy)."""
        return (np.tan(self.cx - self.width / 2), np.tan(self.cx + self.width / 2),
                np.tan(self.cy - self.height / 2), np.tan(self.cy + self.height / 2))


def _omega_corner(u, v):
    return np.arctan(u * v / np.sqrt(1 + u * u + v * v))


def solid_angle(zone: ZoneSpec) -> float:
    """Exact solid angle (sr) of the zone's rectangle on the tangent plane z = 1."""
    u0, u1, v0, v1 = zone.bounds_tan()
    return float(_omega_corner(u1, v1) - _omega_corner(u0, v1) - _omega_corner(u1, v0)
                 + _omega_corner(u0, v0))


_W5, _W4, _H = 0.2092, 0.1676, 0.1934
#: SPAD map 1, zone index i = sensor channel i + 1 (centre zone index 4 = channel 5).
MAP1_ZONES: tuple[ZoneSpec, ...] = (
    ZoneSpec(0.1884, 0.1934, _W5, _H), ZoneSpec(0.1884, 0.0, _W5, _H), ZoneSpec(0.1884, -0.1934, _W5, _H),
    ZoneSpec(0.0, 0.1934, _W4, _H), ZoneSpec(0.0, 0.0, _W4, _H), ZoneSpec(0.0, -0.1934, _W4, _H),
    ZoneSpec(-0.1884, 0.1934, _W5, _H), ZoneSpec(-0.1884, 0.0, _W5, _H), ZoneSpec(-0.1884, -0.1934, _W5, _H),
)

#: The project's single 10°-diagonal detection zone (custom SPAD map, [G]).
DETECTION_ZONE = ZoneSpec(0.0, 0.0, np.deg2rad(10 / np.sqrt(2)), np.deg2rad(10 / np.sqrt(2)))


def zone_rays(zone: ZoneSpec, n_side: int, rng: np.random.Generator,
              blur_deg: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Stratified, jittered rays over a zone, each weighted by its stratum's solid angle.

    The strata are an ``n_side × n_side`` grid on the tangent plane; each carries its exact
    solid angle, so the weights sum to :func:`solid_angle` and the estimate is uniform
    in solid angle (strata differ in Ω by < 1 % over a 12° zone).

    With ``blur_deg`` > 0 every ray is displaced by an isotropic Gaussian offset of that
    standard deviation (tangent plane, ≈ radians near the boresight), keeping its weight:
    the rays then sample the zone rectangle convolved with the Gaussian point-spread
    function (a soft zone edge; total sensitivity unchanged), at no extra ray cost.

    Returns
    -------
    dirs:
        ``(n_side², 3)`` unit directions in the sensor frame.
    domega:
        ``(n_side²,)`` solid angle per ray, sr.
    """
    if n_side < 1:
        raise ValueError(f"n_side must be ≥ 1, got {n_side}")
    if not 0 <= blur_deg <= 5:
        raise ValueError(f"blur_deg must be in [0, 5] degrees, got {blur_deg}")
    u0, u1, v0, v1 = zone.bounds_tan()
    ue = np.linspace(u0, u1, n_side + 1)
    ve = np.linspace(v0, v1, n_side + 1)
    U0, V0 = np.meshgrid(ue[:-1], ve[:-1], indexing="ij")
    U1, V1 = np.meshgrid(ue[1:], ve[1:], indexing="ij")
    domega = (_omega_corner(U1, V1) - _omega_corner(U0, V1) - _omega_corner(U1, V0)
              + _omega_corner(U0, V0)).ravel()
    ju, jv = rng.random((2, n_side * n_side))
    u = U0.ravel() + ju * (U1 - U0).ravel()
    v = V0.ravel() + jv * (V1 - V0).ravel()
    if blur_deg > 0:
        # Drawn after the jitter, so blur_deg = 0 reproduces the unblurred rays exactly.
        u, v = (u, v) + rng.normal(0.0, np.deg2rad(blur_deg), (2, u.size))
    dirs = np.stack([u, v, np.ones_like(u)], axis=-1)
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    return dirs, domega
