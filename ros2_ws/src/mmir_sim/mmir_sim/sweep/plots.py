"""The sweep's pictures: a heatmap per measure over two varied values, line plots per value.

Where more values are varied than a picture shows, the others are held at
the fastest point's values (the page says so).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .measure import MEASURES

DPI = 110
PLOTTED = (
    'speed_m_s',
    'body_lengths_per_s',
    'distance_per_cycle_m',
    'slip_back_share_electronics',
    'slip_back_share_motor',
    'peak_module_speed_m_s',
)
MAX_LINES = 8  # lines per panel; more values: only the fastest point's


def _label(column: str) -> str:
    unit, what = MEASURES[column]
    return what if unit == '1' else f'{what} ({unit})'


def _holding(rows: list[dict], best: dict, free: list[str]) -> list[dict]:
    """The rows whose other inputs equal the best point's."""
    fixed = [k for k in best if k not in free and k not in MEASURES]
    return [r for r in rows if all(r[k] == best[k] for k in fixed)]


def heatmaps(rows: list[dict], best: dict, x: str, y: str, measures, path: Path) -> Path:
    """One panel per measure: the measure over x and y (others at the best point's values)."""
    shown = _holding(rows, best, [x, y])
    xs = sorted({r[x] for r in shown})
    ys = sorted({r[y] for r in shown})
    measures = list(measures)
    fig = Figure(
        figsize=(4.6 * min(len(measures), 3), 3.8 * -(-len(measures) // 3)), layout='constrained'
    )
    for number, column in enumerate(measures, start=1):
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in shown:
            grid[ys.index(r[y]), xs.index(r[x])] = r[column]
        ax = fig.add_subplot(-(-len(measures) // 3), min(len(measures), 3), number)
        image = ax.pcolormesh(_edges(xs), _edges(ys), grid, shading='flat', cmap='viridis')
        fig.colorbar(image, ax=ax, label=_label(column))
        ax.plot(
            best[x], best[y], marker='*', color='white', markersize=12, markeredgecolor='black'
        )
        ax.set_xlabel(x)
        ax.set_ylabel(y)
    fig.savefig(path, dpi=DPI)
    return path


def _text(value) -> str:
    return value if isinstance(value, str) else f'{value:g}'


def _edges(values: list[float]) -> np.ndarray:
    """Cell edges around sorted centres (a single value gets a unit-wide cell)."""
    v = np.asarray(values, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    middle = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - middle[0]], middle, [2 * v[-1] - middle[-1]]])


def lines(rows: list[dict], best: dict, x: str, series: str | None, measures, path: Path) -> Path:
    """One panel per measure against x, a line per value of series (others at the best's)."""
    free = [x] + ([series] if series else [])
    shown = _holding(rows, best, free)
    groups = sorted({r[series] for r in shown}) if series else [None]
    if len(groups) > MAX_LINES:
        groups = [best[series]]
    measures = list(measures)
    fig = Figure(
        figsize=(4.6 * min(len(measures), 3), 3.4 * -(-len(measures) // 3)), layout='constrained'
    )
    for number, column in enumerate(measures, start=1):
        ax = fig.add_subplot(-(-len(measures) // 3), min(len(measures), 3), number)
        for group in groups:
            part = sorted(
                (r for r in shown if series is None or r[series] == group), key=lambda r: r[x]
            )
            ax.plot(
                [r[x] for r in part],
                [r[column] for r in part],
                marker='.',
                label=None if series is None else f'{series} = {_text(group)}',
            )
        ax.set_xlabel(x)
        ax.set_ylabel(_label(column))
        ax.grid(alpha=0.3)
        if series and number == 1:
            ax.legend(fontsize='small')
    fig.savefig(path, dpi=DPI)
    return path
