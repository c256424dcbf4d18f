# SPDX-License-Identifier: MIT
"""Surface reflectance: Lambertian diffuse plus Ward's anisotropic specular lobe.

Values follow sensor-model.md §4.3 (Ward parameters [F]; the rest [G]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Material", "MATERIALS", "brdf_colocated"]


@dataclass(frozen=True)
class Material:
    """A Lambertian + Ward material at 940 nm.

    Attributes
    ----------
    rho_d:
        Diffuse albedo (0..1).
    rho_s:
        Specular albedo of the Ward lobe (0 = pure Lambertian).
    alpha_x, alpha_y:
        Ward roughness (rad) along / across the primitive's tangent (e.g. a tube's axis).
    """

    rho_d: float
    rho_s: float = 0.0
    alpha_x: float = 0.1
    alpha_y: float = 0.1

    def __post_init__(self) -> None:
        if not (0 <= self.rho_d <= 1 and 0 <= self.rho_s <= 1):
            raise ValueError(f"albedos must lie in [0, 1], got rho_d={self.rho_d}, rho_s={self.rho_s}")
        if self.rho_s > 0 and (self.alpha_x <= 0 or self.alpha_y <= 0):
            raise ValueError("Ward roughness alpha_x/alpha_y must be > 0")


#: Named materials (sensor-model.md §4.3).
MATERIALS: dict[str, Material] = {
    "brushed_aluminium": Material(0.12, 0.6, 0.088, 0.13),   # bare CB3 arm tube
    "painted_housing": Material(0.35, 0.1, 0.2, 0.2),        # joint housings / caps
    "masking_tape": Material(0.7),                           # taped tube (the paper's setup)
    "white_foam": Material(0.85),
    "skin": Material(0.55),
    "grey_plastic": Material(0.3),
    "black_foam": Material(0.035),
    "white_plane": Material(0.75),                           # planar-set target (§12)
}


def brdf_colocated(mat: Material, cos_n: np.ndarray, cos_x: np.ndarray, cos_y: np.ndarray) -> np.ndarray:
    """π · f_r(v, v) for a co-located emitter and detector (sensor-model.md §4.1).

    Parameters
    ----------
    cos_n, cos_x, cos_y:
        Components of the unit direction toward the sensor along the surface normal,
        the tangent and the bitangent (cos_n > 0 on lit surfaces).

    Returns
    -------
    numpy.ndarray
        π · (ρ_d/π + f_Ward), dimensionless; multiply by cosθ, O(r), dΩ/r² and k0.
    """
    out = np.full(np.shape(cos_n), mat.rho_d, dtype=float)
    if mat.rho_s > 0:
        c = np.maximum(cos_n, 1e-6)
        expo = -((cos_x / mat.alpha_x) ** 2 + (cos_y / mat.alpha_y) ** 2) / (c * c)
        out = out + mat.rho_s / (4 * mat.alpha_x * mat.alpha_y * c) * np.exp(expo)
    return out
