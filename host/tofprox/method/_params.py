# SPDX-License-Identifier: MIT
"""Detection parameters (defaults = the paper) and the bin-to-distance map.

Bin conventions used throughout :mod:`tofprox.method`
-----------------------------------------------------
* Bin indices are **absolute, 0-based indices of the 128-bin TMF8820 histogram**.
* Bin ranges are **inclusive** pairs ``(first, last)``.
* ``window`` is the preprocessing window: the bins the firmware reports (1..80, i.e. 80 bins;
  bin 0 is not transferred). The KDE ambient estimate and the L1 normalisation run over it.
* ``trim`` is the detection range: the bins compared with the reference model. The paper's
  ``(15, 80)`` is read as bins 15..80 inclusive = 66 bins (the peak at bin ~14 is distance 0).
  It must lie inside ``window``. ``trim=None`` (the "no trimming" ablation) uses the whole window.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tofprox.errors import ConfigError

__all__ = ["BinDistanceMap", "DetectionParams", "N_BINS", "SUBBIN_METHODS"]

#: Bins per TMF8820 channel.
N_BINS = 128

#: Accepted values of :attr:`DetectionParams.subbin_peak`.
SUBBIN_METHODS = ("none", "parabolic", "gaussian", "spline")


@dataclass(frozen=True)
class BinDistanceMap:
    """Affine map from a (possibly fractional) absolute bin index to a distance in metres.

    ``distance_m = slope_m_per_bin * bin + intercept_m``. Defaults: the paper's
    ``0.01387 * i_peak - 0.1825`` (Sifferman et al. 2023).
    """

    slope_m_per_bin: float = 0.01387
    intercept_m: float = -0.1825

    def __post_init__(self) -> None:
        if not self.slope_m_per_bin > 0:
            raise ConfigError(f"bin->distance slope must be > 0 m/bin, got {self.slope_m_per_bin}",
                              "fit one with tofprox.method.fit_bin_distance or use the default")

    def distance_m(self, bin_index):
        """Distance in m of a bin index (scalar or array)."""
        return self.slope_m_per_bin * bin_index + self.intercept_m

    def bin_index(self, distance_m):
        """Fractional bin index of a distance in m (inverse of :meth:`distance_m`)."""
        return (distance_m - self.intercept_m) / self.slope_m_per_bin

    def to_dict(self) -> dict:
        return {"slope_m_per_bin": self.slope_m_per_bin, "intercept_m": self.intercept_m}


@dataclass(frozen=True)
class DetectionParams:
    """Every knob of the method. The defaults are the paper's.

    Attributes
    ----------
    t:
        Likelihood threshold; bin i is flagged when ``p_i < t``.
    c:
        Minimum number of contiguous flagged bins for a segment (a detection).
    kde_sigma:
        Kernel bandwidth of the KDE ambient (DC) estimate, in counts.
    window:
        Preprocessing window, inclusive absolute bins (the bins the firmware reports).
    trim:
        Detection range, inclusive absolute bins, inside ``window``; None = no trimming
        (use the whole window).
    variance_floor_counts2:
        Lower bound of the interpolated variance, in counts² of the raw histogram (1 count² =
        the Poisson variance of a bin with a mean of one count). For preprocessed models it is
        converted to normalised units with the model's typical L1 norm
        (``floor / scale_counts**2``), so zero-variance bins cannot divide by zero.
    bin_to_distance:
        Bin index -> distance map.
    subbin_peak:
        "none" (integer argmax, the paper), "parabolic" (3-point parabola through the peak),
        "gaussian" (3-point Gaussian, i.e. a parabola through the logarithms) or "spline"
        (maximum of a cubic spline through the peak's neighbourhood).
    preprocess:
        Ambient removal + L1 normalisation on/off ("no preprocessing" ablation). The
        reference model must have been built with the same setting.
    calibrate:
        Add the power-on calibration offset h_calib on/off ("no calibration" ablation).
    interpolation:
        "auto" (the model's own: "kuhn" on a regular grid, "delaunay" otherwise),
        "kuhn", "delaunay" or "nearest".
    """

    t: float = 0.001
    c: int = 4
    kde_sigma: float = 5.0
    window: tuple[int, int] = (1, 80)
    trim: tuple[int, int] | None = (15, 80)
    variance_floor_counts2: float = 1.0
    bin_to_distance: BinDistanceMap = field(default_factory=BinDistanceMap)
    subbin_peak: str = "none"
    preprocess: bool = True
    calibrate: bool = True
    interpolation: str = "auto"

    def __post_init__(self) -> None:
        if isinstance(self.bin_to_distance, dict):      # e.g. from a TOML [detection] table
            object.__setattr__(self, "bin_to_distance", BinDistanceMap(**self.bin_to_distance))
        if not isinstance(self.bin_to_distance, BinDistanceMap):
            raise ConfigError(f"bin_to_distance must be a BinDistanceMap or a dict of its fields, "
                              f"got {self.bin_to_distance!r}")
        if not 0 < self.t <= 1:
            raise ConfigError(f"threshold t must be in (0, 1], got {self.t}")
        if int(self.c) != self.c or self.c < 1:
            raise ConfigError(f"minimum segment length c must be an integer >= 1, got {self.c}")
        if not self.kde_sigma > 0:
            raise ConfigError(f"kde_sigma must be > 0 counts, got {self.kde_sigma}")
        w0, w1 = _check_range("window", self.window, (0, N_BINS - 1))
        object.__setattr__(self, "window", (w0, w1))
        if self.trim is not None:
            object.__setattr__(self, "trim", _check_range("trim", self.trim, (w0, w1)))
        if not self.variance_floor_counts2 > 0:
            raise ConfigError("variance_floor_counts2 must be > 0 counts²",
                              "the floor keeps zero-variance bins from dividing by zero")
        if self.subbin_peak not in SUBBIN_METHODS:
            raise ConfigError(f"subbin_peak must be one of {SUBBIN_METHODS}, got {self.subbin_peak!r}")
        if self.interpolation not in ("auto", "kuhn", "delaunay", "nearest"):
            raise ConfigError(f"interpolation must be auto, kuhn, delaunay or nearest, "
                              f"got {self.interpolation!r}")

    @property
    def detection_bins(self) -> tuple[int, int]:
        """The inclusive absolute bin range compared with the model (trim, or window if None)."""
        return self.trim if self.trim is not None else self.window


def _check_range(name: str, value, bounds: tuple[int, int]) -> tuple[int, int]:
    try:
        first, last = (int(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{name} must be a pair of ints (first, last), got {value!r}") from exc
    if not bounds[0] <= first < last <= bounds[1]:
        raise ConfigError(f"{name} = ({first}, {last}) must satisfy "
                          f"{bounds[0]} <= first < last <= {bounds[1]} (inclusive absolute bins)")
    return first, last
