# SPDX-License-Identifier: MIT
"""The numbers and claims of the paper (Sifferman, Gupta, Gleicher, RA-L 2025), for the report.

These are the only numbers in the evaluation that are not computed: they are printed *beside*
ours. Figures without printed numbers are represented by the paper's claims about them.
"""

from __future__ import annotations

__all__ = ["PAPER"]

PAPER = {
    "self_detection": {
        "claims": [
            "self-detection rate rises as sampling density falls",
            "linear interpolation gives a lower self-detection rate than nearest neighbour",
            "a 30° grid performs about like the 15° grid with an order of magnitude fewer samples",
        ],
    },
    "true_positive": {
        "tpr": 0.789,
        "n_captures": 275,
        "claims": [
            "the 4 cm foam strip and the finger are easiest to detect at all distances",
            "the hand and the 1 cm and 2 cm strips are rarely detected beyond 19 cm",
        ],
    },
    "distance": {
        "mae_cm": 2.08,
        "baseline_max_cm": 5.0,
        "claims": [
            "the on-chip baseline (best of two estimates) never reports beyond ~5 cm, the robot",
        ],
    },
    "fov": {
        "claims": [
            "detection is less likely at 4 cm from the surface and much less likely at 6 cm+",
            "the maximum detection proximity is about the same at every distance",
        ],
    },
    "nlos": {
        "claims": ["false positives are much more likely with an object outside the FoV (6/8 cm)"],
    },
    "roc": {
        "claims": ["varying t or c trades TPR against FPR (operating points on a ROC curve)"],
    },
    "ablation": {
        "base": {"tpr": 0.789, "fpr": 0.002},
        "no_preprocessing": {"tpr": 0.785, "fpr": 0.002},
        "no_calibration": {"tpr": 0.996, "fpr": 0.917},
        "no_trimming": {"tpr": 0.938, "fpr": 0.706},
    },
    "ambient": {
        "lux": {"dark": "<0.1", "dim_led": "100", "fluorescent": "500", "halogen": "1000"},
        "base": {"dark": 0.0099, "dim_led": 0.0198, "fluorescent": 0.0099, "halogen": 0.1782},
        "no_preprocessing": {"dark": 0.0198, "dim_led": 0.0198, "fluorescent": 0.1089,
                             "halogen": 1.0000},
    },
}
