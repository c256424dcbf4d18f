# SPDX-License-Identifier: MIT
"""Parameters of tofprox's own detector: the paper's knobs plus named feature switches.

Every feature is a principled default, not a value tuned on a simulator:

* ``displacement`` - expected histogram between nodes by 1-D optimal transport of the node
  profiles (:mod:`._displacement`) instead of a linear blend: a moving peak stays one peak.
* ``interpolation_variance`` - the leave-one-node-out interpolation error (:mod:`._loo`) added
  to the variance between nodes (0 at the nodes).
* ``excess_peak`` - distance from the peak of the excess h - mu, runs split where the excess
  changes sign or dips significantly between two maxima (:mod:`._excess`).
* ``subbin_position`` - the object's position inside its segment to a fraction of a bin: the
  vertex of the Gaussian through the segment's highest bin and its two neighbours
  (:func:`~tofprox.method._excess.subbin_position`; of the excess with ``excess_peak``, else of h).
  It replaces ``base.subbin_peak`` in tofprox's detector. The integer peak alone costs about a
  quarter of a bin (3.5 mm) of MAE.
* ``ambient_variance`` - the Poisson variance of the frame's measured ambient (DC) level, beyond
  the reference sweep's, added to the variance.
* ``ambient_normalisation`` - the expected mean scaled down by the share of the frame's L1 norm
  that the extra ambient's shot noise adds (a brighter ambient makes every return look weaker
  after L1 normalisation).
* ``planar_map`` - the bin->distance map fitted on the real planar set with the same position
  estimator (:data:`PLANAR_MAP_GAUSSIAN` with ``subbin_position``, else :data:`PLANAR_MAP`)
  instead of the paper's.
* ``k_of_n`` - temporal filter for streams (:class:`~tofprox.method.KOfN`): a detection needs k
  detecting frames among the last n. Per-frame results (``detect``) are never filtered.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from tofprox.errors import ConfigError
from tofprox.method._params import BinDistanceMap, DetectionParams
from tofprox.zones import CENTRE_ZONE

__all__ = ["TofproxParams", "FEATURES", "PLANAR_MAP", "PLANAR_MAP_GAUSSIAN", "ZONE_PLANAR_MAPS",
           "ZONE_PLANAR_MAPS_GAUSSIAN", "ablation_variants", "detection_zone"]


#: The bin->distance map fitted on the UW planar set (ProximityPlanarRecovery, centre zone,
#: 141 frames at 0.05-0.40 m, integer peak of the preprocessed, trimmed histogram): 5-fold
#: cross-validated MAE 3.59 mm, bias +0.00 mm (the paper's map: MAE 9.60 mm, bias -9.60 mm).
#: Reproduced from the data by tests/method/test_tofprox_distance.py (skipped without the data).
PLANAR_MAP = BinDistanceMap(slope_m_per_bin=0.013831553, intercept_m=-0.171798814)

#: The same fit with the 3-point Gaussian sub-bin peak (``subbin_peak="gaussian"``, the estimator
#: of ``subbin_position``): 5-fold cross-validated MAE 1.14 mm, bias +0.00 mm (the paper's map
#: with that peak: MAE 7.96 mm, bias -7.96 mm). Reproduced by tests/method/test_tofprox_distance.py.
PLANAR_MAP_GAUSSIAN = BinDistanceMap(slope_m_per_bin=0.013842449, intercept_m=-0.173747626)

#: Zone z's own map (index = 0-based zone = sensor channel - 1), fitted the same way on zone z's
#: histograms of the same 141 planar captures, integer peak. Truth is the plane's distance D: the
#: distance from the sensor to the plane's closest point (the eval's truth, the object's closest
#: point). An outer zone sees the plane at a slant, so its peak moves ~1-3 % more per metre than
#: the centre zone's and starts from its own zero; the data separate the two (a per-zone slope
#: cross-validates better than the centre's slope with a per-zone intercept, by up to 1.8 mm), so
#: slope and intercept are both per zone. Centre zone (4) = PLANAR_MAP. Figures: docs/sensor.md.
ZONE_PLANAR_MAPS = (
    BinDistanceMap(0.013612726, -0.166486555),
    BinDistanceMap(0.013772617, -0.164931111),
    BinDistanceMap(0.013713211, -0.164999831),
    BinDistanceMap(0.013526072, -0.169750266),
    PLANAR_MAP,
    BinDistanceMap(0.013939516, -0.177367592),
    BinDistanceMap(0.013586503, -0.170839385),
    BinDistanceMap(0.013486712, -0.176636208),
    BinDistanceMap(0.013392910, -0.174602626),
)

#: The same per-zone fits with the 3-point Gaussian peak; centre zone (4) = PLANAR_MAP_GAUSSIAN.
#: Both tables are reproduced from the data by tests/method/test_zone_distance_maps.py.
ZONE_PLANAR_MAPS_GAUSSIAN = (
    BinDistanceMap(0.013672153, -0.169695945),
    BinDistanceMap(0.013820433, -0.167640364),
    BinDistanceMap(0.013722501, -0.166604789),
    BinDistanceMap(0.013548007, -0.171641169),
    PLANAR_MAP_GAUSSIAN,
    BinDistanceMap(0.013963711, -0.179729215),
    BinDistanceMap(0.013652784, -0.174079106),
    BinDistanceMap(0.013503297, -0.178472693),
    BinDistanceMap(0.013417100, -0.176444226),
)

#: The per-frame feature switches, in ablation order.
FEATURES = ("displacement", "interpolation_variance", "excess_peak", "subbin_position",
            "ambient_variance", "ambient_normalisation", "planar_map")


@dataclass(frozen=True)
class TofproxParams:
    """Settings of :class:`~tofprox.method.TofproxDetector` (defaults: every feature on).

    Attributes
    ----------
    base : the paper's knobs (t, c, window, trim, KDE bandwidth, calibration, ...). Its
        ``bin_to_distance`` is used unless ``planar_map`` is on.
    displacement, interpolation_variance, excess_peak, subbin_position, ambient_variance,
    ambient_normalisation, planar_map :
        feature switches (module docstring).
    levels : quantile levels of the displacement interpolation (per node profile).
    k_of_n : ``(k, n)`` of the stream filter; ``(1, 1)`` = no filtering.
    zone : 0-based zone (0..8) whose planar map is read; None = the model's channel
        (``metadata["channel"]`` - 1), or the centre zone for a model that names none.
    """

    base: DetectionParams = field(default_factory=DetectionParams)
    displacement: bool = True
    interpolation_variance: bool = True
    excess_peak: bool = True
    subbin_position: bool = True
    ambient_variance: bool = True
    ambient_normalisation: bool = True
    planar_map: bool = True
    levels: int = 128
    k_of_n: tuple[int, int] = (1, 1)
    zone: int | None = None

    def __post_init__(self) -> None:
        if isinstance(self.base, dict):
            object.__setattr__(self, "base", DetectionParams(**self.base))
        if not isinstance(self.base, DetectionParams):
            raise ConfigError(f"TofproxParams.base must be DetectionParams, got {self.base!r}")
        if int(self.levels) != self.levels or self.levels < 8:
            raise ConfigError(f"levels must be an integer >= 8, got {self.levels}")
        try:
            k, n = (int(v) for v in self.k_of_n)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"k_of_n must be a pair (k, n), got {self.k_of_n!r}") from exc
        if not 1 <= k <= n:
            raise ConfigError(f"k_of_n = ({k}, {n}) needs 1 <= k <= n",
                              "e.g. (2, 3): two detecting frames among the last three")
        object.__setattr__(self, "k_of_n", (k, n))
        if self.zone is not None and not (isinstance(self.zone, int) and 0 <= self.zone < 9):
            raise ConfigError(f"zone must be 0..8 (sensor channel - 1), got {self.zone!r}")

    @property
    def bin_to_distance(self) -> BinDistanceMap:
        """The bin->distance map in use: with ``planar_map``, the one fitted with the position
        estimator in use (a map belongs to the estimator it was fitted with)."""
        if not self.planar_map:
            return self.base.bin_to_distance
        return PLANAR_MAP_GAUSSIAN if self.subbin_position else PLANAR_MAP

    def distance_map(self, zone: int) -> BinDistanceMap:
        """The map of 0-based ``zone`` (0..8): with ``planar_map``, that zone's own planar fit
        (:data:`ZONE_PLANAR_MAPS_GAUSSIAN` / :data:`ZONE_PLANAR_MAPS`), else the base's map."""
        if not self.planar_map:
            return self.base.bin_to_distance
        return (ZONE_PLANAR_MAPS_GAUSSIAN if self.subbin_position else ZONE_PLANAR_MAPS)[zone]

    @property
    def peak_method(self) -> str:
        """The position estimator inside a segment (a ``DetectionParams.subbin_peak`` value)."""
        return "gaussian" if self.subbin_position else self.base.subbin_peak

    @classmethod
    def none(cls, base: DetectionParams | None = None) -> TofproxParams:
        """Every feature off: the paper's per-frame method (the ablation's baseline)."""
        return cls(base=base or DetectionParams(), **{f: False for f in FEATURES})

    @classmethod
    def only(cls, feature: str, base: DetectionParams | None = None) -> TofproxParams:
        """One feature on, the others off."""
        if feature not in FEATURES:
            raise ConfigError(f"unknown feature {feature!r}", f"use one of {', '.join(FEATURES)}")
        return replace(cls.none(base), **{feature: True})

    def features_on(self) -> tuple[str, ...]:
        return tuple(f for f in FEATURES if getattr(self, f))


def detection_zone(model, zone: int | None = None) -> int:
    """The 0-based zone a detector on ``model`` watches: ``zone`` if given, else the model's
    ``metadata["channel"]`` - 1 (sensor channels 1..9 are zones 0..8), else the centre zone."""
    if zone is not None:
        return int(zone)
    channel = getattr(model, "metadata", {}).get("channel")
    if channel is None:
        return CENTRE_ZONE
    if not 1 <= int(channel) <= 9:
        raise ConfigError(f"the model is of sensor channel {channel}, not a zone (1..9)",
                          "build the model from a zone's channel (channel 5 = centre zone)")
    return int(channel) - 1


def ablation_variants(base: DetectionParams | None = None) -> dict[str, TofproxParams]:
    """The ablation: ``{"none": ..., "<feature> only": ..., "all": ...}`` over :data:`FEATURES`."""
    out = {"none": TofproxParams.none(base)}
    out.update({f"{f} only": TofproxParams.only(f, base) for f in FEATURES})
    out["all"] = TofproxParams(base=base or DetectionParams())
    return out
