"""The design paper's numbers, each written once, and its accuracy measure.

Table II (Section 7.2.2), the slip and peak speed figures and the tracking
errors of Section 7.2.1.1 (the dev set's tables.yaml holds the same), with
the paper's model accuracy, 100 - |error| %, and the relative errors the
effect fits minimise.
"""

from __future__ import annotations

import math

import numpy as np

SURFACES = (
    'anodized_aluminum',
    'floor_tiles',
    'polished_wood',
    'composite_wood',
    'concrete_brick',
    'carpet',
)

# Table II of the paper (Section 7.2.2), mm/s: simulated V1, V2, experimental V1, V2.
TABLE_II_MM_S = {
    'anodized_aluminum': (0.0, 0.0, 0.0, 0.0),
    'floor_tiles': (7.5, 38.7, 10.3, 41.2),
    'polished_wood': (9.2, 69.5, 11.1, 86.9),
    'composite_wood': (11.1, 123.1, 11.7, 106.5),
    'concrete_brick': (10.3, 107.8, 11.1, 103.9),
    'carpet': (12.5, 140.1, 12.7, 137.9),
}
SIM_V1, SIM_V2, EXP_V1, EXP_V2 = range(4)  # Table II columns
ROBOT_HZ = {'mmir_v1': 1.0, 'mmir_v2': 6.0}  # crank frequency of each robot's column
ROBOT_COLUMN = {'mmir_v1': SIM_V1, 'mmir_v2': SIM_V2}

# Section 7.2.1.1, V2 on carpet, by crank frequency (Hz).
PAPER_PEAK_SPEED_MM_S = {2.0: 210.0, 6.0: 470.0}
PAPER_SLIP_PERCENT = {2.0: (7.77, 0.04), 6.0: (9.4, 5.0)}  # electronics, motor
# (mean, std) of the tracking errors (Figs. 7, 8), mm and mm/s.
PAPER_TRACKING = {
    2.0: {'position_mm': (13.2, 4.4), 'velocity_mm_s': (-2.6, 28.0)},
    6.0: {'position_mm': (3.8, 19.8), 'velocity_mm_s': (-42.2, 73.1)},
}
MASS_SPLIT_PAPER = 0.45  # 45 % of the mass on the front (electronics) module


def experimental_mm_s(surfaces=SURFACES) -> np.ndarray:
    """Table II's experimental V2 speeds (mm/s)."""
    return np.array([TABLE_II_MM_S[s][EXP_V2] for s in surfaces])


def zero_speed_scale_mm_s() -> float:
    """The speed (mm/s) an error is measured against where the paper measured 0.

    The slowest speed measured on a surface where the robot moved: a model
    speed on aluminium counts like the same error relative to that surface.
    """
    return min(v for v in experimental_mm_s() if v > 0.0)


def relative_errors(model_mm_s, surfaces=SURFACES) -> np.ndarray:
    """(model - experiment) / scale per surface; scale is the experiment or, at 0, the floor."""
    exp = experimental_mm_s(surfaces)
    scale = np.where(exp > 0.0, exp, zero_speed_scale_mm_s())
    return (np.asarray(model_mm_s, float) - exp) / scale


def accuracy_percent(model_mm_s: float, measured_mm_s: float) -> float:
    """100 - |error| % as the paper scores its model; NaN where the measurement is 0."""
    if measured_mm_s == 0.0:
        return math.nan
    return 100.0 - 100.0 * abs(model_mm_s - measured_mm_s) / measured_mm_s


def paper_accuracy(column_sim: int, column_exp: int) -> dict[str, float]:
    """The paper's model against its experiment, per moving surface (%)."""
    return {
        s: accuracy_percent(TABLE_II_MM_S[s][column_sim], TABLE_II_MM_S[s][column_exp])
        for s in SURFACES
        if TABLE_II_MM_S[s][column_exp] > 0.0
    }


def accuracies(speeds: dict[str, float]) -> dict[str, float]:
    """Accuracy (%) of model speeds {surface: mm/s} against the experiment, moving surfaces."""
    return {
        s: accuracy_percent(v, TABLE_II_MM_S[s][EXP_V2])
        for s, v in speeds.items()
        if TABLE_II_MM_S[s][EXP_V2] > 0.0
    }
