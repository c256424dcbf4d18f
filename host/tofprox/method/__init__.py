# SPDX-License-Identifier: MIT
"""Detection: the method of Sifferman, Gupta & Gleicher (RA-L 2025), exact, and tofprox's own.

From a raw 128-bin histogram and a joint state to "object at d metres" or "nothing":
calibration offset -> KDE-mode ambient removal + L1 normalisation -> trim -> expected
histogram at q (Kuhn / Delaunay / nearest interpolation of a reference model) -> per-bin
likelihood -> segments -> peak -> distance. Defaults are the paper's (:class:`DetectionParams`).

Two detectors share the model, the calibration and the result types; pick one by name with
:func:`make_detector` (``"paper"``, the default, or ``"tofprox"``):

* :class:`Detector` - the paper's method, exactly.
* :class:`TofproxDetector` - with the features of :class:`TofproxParams`, each a switch for the
  ablation (:func:`ablation_variants`: none, each alone, all): displacement interpolation and
  the leave-one-out interpolation variance, distance from the peak of the excess over the
  expected histogram, ambient-aware variance and normalisation, the planar-fitted bin map.

Around them: :class:`KOfN` / :func:`k_of_n` (temporal filter, streaming and batch),
:class:`ZoneFusion` (nine zones, the closest object and its zone) and, for the sweep,
:mod:`tofprox.sweep_adaptive` (adaptive reference sampling).

Example
-------
>>> model = ReferenceModel.from_arrays(J, hists)            # doctest: +SKIP
>>> cal = calibrate(model, frames_at_j1, boot_counter=7)    # doctest: +SKIP
>>> make_detector("paper", model, DetectionParams(), cal).detect(hist, q).distance_m  # doctest: +SKIP
>>> make_detector("tofprox", model, TofproxParams(), cal).detect(H, Q).distance_m     # doctest: +SKIP
"""

from tofprox.method._calibration import Calibration, calibrate
from tofprox.method._detect import Detector
from tofprox.method._results import Detection, DetectionBatch, Segment
from tofprox.method._distance_fit import (DistanceFitReport, cross_validate_bin_distance,
                                          fit_bin_distance, peak_positions)
from tofprox.method._interpolate import (DelaunayInterpolator, GridSpec, KuhnInterpolator,
                                         NearestInterpolator)
from tofprox.method._model import MODEL_FORMAT_VERSION, ReferenceModel
from tofprox.method._params import BinDistanceMap, DetectionParams
from tofprox.method._planar import (format_planar_report, format_zone_map_report, planar_distance_report,
                                    zone_map_report)
from tofprox.method._preprocess import kde_density, kde_mode, remove_ambient
from tofprox.method._select import DEFAULT_DETECTOR, DETECTORS, make_detector
from tofprox.method._temporal import (LATENCY_PRESETS, FilteredDetection, KOfN, KOfNDetector, k_of_n,
                                     parse_k_of_n)
from tofprox.method._tofprox import TofproxDetector
from tofprox.method._tofprox_params import (FEATURES, PLANAR_MAP, PLANAR_MAP_GAUSSIAN, ZONE_PLANAR_MAPS,
                                            ZONE_PLANAR_MAPS_GAUSSIAN, TofproxParams, ablation_variants)
from tofprox.method._validate import InvalidInputError
from tofprox.method._zones import N_ZONES, FusedBatch, FusedDetection, ZoneFusion

__all__ = [
    "DEFAULT_DETECTOR",
    "DETECTORS",
    "FEATURES",
    "FusedBatch",
    "FusedDetection",
    "FilteredDetection",
    "KOfN",
    "KOfNDetector",
    "LATENCY_PRESETS",
    "N_ZONES",
    "ZoneFusion",
    "PLANAR_MAP",
    "PLANAR_MAP_GAUSSIAN",
    "ZONE_PLANAR_MAPS",
    "ZONE_PLANAR_MAPS_GAUSSIAN",
    "TofproxDetector",
    "TofproxParams",
    "ablation_variants",
    "k_of_n",
    "parse_k_of_n",
    "make_detector",
    "BinDistanceMap",
    "Calibration",
    "DelaunayInterpolator",
    "Detection",
    "DetectionBatch",
    "DetectionParams",
    "Detector",
    "DistanceFitReport",
    "GridSpec",
    "InvalidInputError",
    "KuhnInterpolator",
    "MODEL_FORMAT_VERSION",
    "NearestInterpolator",
    "ReferenceModel",
    "Segment",
    "calibrate",
    "cross_validate_bin_distance",
    "fit_bin_distance",
    "format_planar_report",
    "format_zone_map_report",
    "zone_map_report",
    "kde_density",
    "kde_mode",
    "peak_positions",
    "planar_distance_report",
    "remove_ambient",
]
