# SPDX-License-Identifier: MIT
"""Sensor electronics: IRF, crosstalk, ambient, pile-up, gain, Poisson noise, 24-bit cap.

Steps 6–10 of sensor-model.md §1, applied to per-pulse fine transients from
:mod:`tofprox.sim.renderer`. Everything is per laser pulse until the final multiplication
by the number of pulses N = 1000 × kilo-iterations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tofprox.interfaces import N_BINS
from tofprox.sim.pulse import REFERENCE_IRF, ZERO_BIN, ZONE_IRF, IrfShape, kernel_matrix

__all__ = ["COUNT_CAP", "REFERENCE_PULSES", "AMBIENT_PRESETS", "ElectronicsParams", "PowerState",
           "ambient_level", "irf_bins", "zone_counts", "reference_counts", "pile_up", "sample_counts"]

#: Largest count a bin can hold (24 bits).
COUNT_CAP = 2 ** 24 - 1
#: Pulses per frame at which the [M] magnitudes were measured (4000 kilo-iterations).
REFERENCE_PULSES = 4_000_000

#: Ambient level A per lighting preset [G]. A = 1 gives ≈60 counts/bin on the 10° zone
#: (the indoor level measured in LCSPCData). The paper's reference lighting is dim LED.
AMBIENT_PRESETS: dict[str, float] = {
    "dark": 0.05,
    "dim_led": 1.0,
    "fluorescent": 2.0,
    "halogen": 15.0,
}


def ambient_level(preset_or_level) -> float:
    """Ambient level A from a preset name or a non-negative number."""
    if isinstance(preset_or_level, str):
        if preset_or_level not in AMBIENT_PRESETS:
            raise ValueError(f"unknown ambient preset {preset_or_level!r}; choose one of "
                             f"{', '.join(AMBIENT_PRESETS)} or pass a number ≥ 0")
        return AMBIENT_PRESETS[preset_or_level]
    level = float(preset_or_level)
    if not level >= 0:
        raise ValueError(f"ambient level must be ≥ 0, got {preset_or_level}")
    return level


@dataclass(frozen=True)
class ElectronicsParams:
    """Sensor constants (sensor-model.md §5–§6; magnitudes per 4·10⁶ pulses).

    Attributes
    ----------
    ambient_per_sr:
        Ambient counts per bin per sr at A = 1 and albedo 0.5 [M].
    crosstalk_counts:
        Area of the crosstalk peak at b(0), counts (bare sensor ≈150 [M]).
    pileup_channels:
        Effective number of first-photon channels M of the Coates model [M].
    reference_peak_counts, reference_dc, reference_centre:
        Reference channel: peak counts, DC counts/bin, Gaussian centre (bins) [M].
    zone_irf, reference_irf:
        Pulse shapes.
    """

    ambient_per_sr: float = 3.9e3
    crosstalk_counts: float = 150.0
    pileup_channels: float = 1.2
    reference_peak_counts: float = 5.6e4
    reference_dc: float = 4.0
    reference_centre: float = 13.4
    zone_irf: IrfShape = ZONE_IRF
    reference_irf: IrfShape = REFERENCE_IRF


@dataclass(frozen=True)
class PowerState:
    """State drawn once per simulated power-up (sensor-model.md §6.4).

    Attributes
    ----------
    gain:
        Multiplies all counts, ~N(1, 0.03).
    shift:
        Time shift of every return, bins, ~N(0, 0.05).
    crosstalk_scale:
        Multiplies the crosstalk peak, ~U(0.8, 1.2).
    """

    gain: float = 1.0
    shift: float = 0.0
    crosstalk_scale: float = 1.0

    @classmethod
    def draw(cls, rng: np.random.Generator) -> "PowerState":
        """A random power-up state."""
        return cls(float(rng.normal(1.0, 0.03)), float(rng.normal(0.0, 0.05)),
                   float(rng.uniform(0.8, 1.2)))


def irf_bins(shape: IrfShape, mode_bin: float, n_bins: int = N_BINS) -> np.ndarray:
    """Unit-area bin-integrated IRF with its mode at ``mode_bin`` (bins)."""
    edges = np.arange(n_bins + 1) - 0.5
    return np.diff(shape.cdf(edges - (mode_bin - shape.mode_offset)))


def pile_up(rate: np.ndarray, channels: float) -> np.ndarray:
    """Expected detections per pulse after first-photon pile-up (M-channel Coates model).

    ``rate`` (..., bins) are the per-pulse rates λ_i; returns M(1 − e^(−λ_i/M))·e^(−Σ_{j<i}λ_j/M).
    """
    before = np.cumsum(rate, axis=-1) - rate
    return channels * (-np.expm1(-rate / channels)) * np.exp(-before / channels)


def zone_counts(transient: np.ndarray, ambient_weight: np.ndarray, *, power: PowerState = PowerState(),
                ambient: float = 1.0, n_pulses: int = REFERENCE_PULSES,
                params: ElectronicsParams = ElectronicsParams()) -> np.ndarray:
    """Noise-free expected counts of zone channels.

    Parameters
    ----------
    transient:
        ``(..., n_bins·fine)`` per-pulse fine transient.
    ambient_weight:
        ``(...)`` ambient solid-angle weight (sr, albedo-scaled).
    power:
        Power-up state (gain, time shift, crosstalk scale).
    ambient:
        Ambient level A (see :data:`AMBIENT_PRESETS`).
    n_pulses:
        Laser pulses per frame (1000 × kilo-iterations).

    Returns
    -------
    ``(..., n_bins)`` expected counts (float), before Poisson noise and the 24-bit cap.
    """
    n_fine = transient.shape[-1]
    n_bins = N_BINS
    k = kernel_matrix(params.zone_irf, power.shift, n_bins, n_fine // n_bins)
    rate = transient @ k
    xt = params.crosstalk_counts * power.crosstalk_scale / REFERENCE_PULSES
    rate = rate + xt * irf_bins(params.zone_irf, ZERO_BIN + power.shift, n_bins)
    rate = rate + (ambient * params.ambient_per_sr / REFERENCE_PULSES) * np.asarray(ambient_weight)[..., None]
    return power.gain * n_pulses * pile_up(rate, params.pileup_channels)


def reference_counts(*, power: PowerState = PowerState(), n_pulses: int = REFERENCE_PULSES,
                     params: ElectronicsParams = ElectronicsParams()) -> np.ndarray:
    """Noise-free expected counts of the reference channel (channel 0), ``(n_bins,)``."""
    shape = params.reference_irf
    unit = irf_bins(shape, params.reference_centre + shape.mode_offset + power.shift)
    peak_fraction = irf_bins(shape, 14.0).max()
    area = params.reference_peak_counts / peak_fraction / REFERENCE_PULSES
    rate = area * unit + params.reference_dc / REFERENCE_PULSES
    return power.gain * n_pulses * pile_up(rate, params.pileup_channels)


def sample_counts(mean: np.ndarray, rng: np.random.Generator, n_frames: int | None = None) -> np.ndarray:
    """Poisson counts of expected counts ``mean``, capped at 2²⁴ − 1, as uint32.

    With ``n_frames`` the result has a new axis 1 of that length: ``(N, n_frames, ...)``
    for ``mean`` of shape ``(N, ...)``.
    """
    mean = np.asarray(mean, dtype=float)
    if n_frames is not None:
        mean = np.broadcast_to(mean[:, None], (mean.shape[0], n_frames) + mean.shape[1:])
    counts = rng.poisson(np.maximum(mean, 0.0))
    return np.minimum(counts, COUNT_CAP).astype(np.uint32)
