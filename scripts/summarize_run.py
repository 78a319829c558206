"""Summarize an mmir-trajectory-v1 CSV run: how far, how fast, which way, and where it ended.

Usage: python scripts/summarize_run.py RUN.csv

The robot's position is the midpoint of the two module centres, its heading the electronics
module's (phi1, the heading of base_link). Printed:

- path length: the distance travelled along the midpoint's path (sum of its steps);
- displacement: the straight line from the first to the last position;
- speed while crawling: path length covered while the crank turns (commanded crank_hz > 0)
  over the time it turns, so standing still before or after the run does not dilute it; and
  that path per crank cycle (cycles: the integral of crank_hz over time), the figure to hold
  against ``mmir-model compare``'s measured displacement per cycle;
- heading change: the unwrapped change of phi1 (a full turn is 360 deg, not 0);
- the end: position relative to the start in the start's frame (forward, left) and the heading.
"""

import csv
import math
import sys

import numpy as np

COLUMNS = ('t', 'x1', 'y1', 'phi1', 'x2', 'y2', 'phi2', 'crank_hz', 'theta_cmd')


def read_rows(path):
    """Rows of the CSV as dicts of floats; SystemExit with one line naming the problem."""
    with open(path, newline='') as f:
        lines = [line for line in f if line.strip() and not line.startswith('#')]
    reader = csv.DictReader(lines)
    missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
    if missing:
        sys.exit(f'summarize: {path}: missing column(s) {", ".join(missing)}')
    rows = []
    for lineno, row in enumerate(reader, start=2):
        try:
            rows.append({c: float(row[c]) for c in COLUMNS})
        except (TypeError, ValueError):
            sys.exit(f'summarize: {path}: data row {lineno}: a cell is not a number')
    if len(rows) < 2:
        sys.exit(f'summarize: {path}: fewer than two samples')
    return rows


def summarize(rows):
    """The run's numbers (SI units: s, m, m/s, rad; see the module docstring)."""
    col = {c: np.array([r[c] for r in rows]) for c in COLUMNS}
    t = col['t']
    x = 0.5 * (col['x1'] + col['x2'])
    y = 0.5 * (col['y1'] + col['y2'])
    steps = np.hypot(np.diff(x), np.diff(y))
    crawling = col['crank_hz'][:-1] > 0.0  # the command in force over each step
    crawl_time = float(np.sum(np.diff(t)[crawling]))
    cycles = float(np.sum((col['crank_hz'][:-1] * np.diff(t))[crawling]))
    heading = np.unwrap(col['phi1'])
    dx, dy = x[-1] - x[0], y[-1] - y[0]
    cos0, sin0 = math.cos(heading[0]), math.sin(heading[0])
    return {
        'samples': len(rows),
        'duration_s': float(t[-1] - t[0]),
        'path_length_m': float(steps.sum()),
        'displacement_m': float(math.hypot(dx, dy)),
        'crawl_time_s': crawl_time,
        'crawl_speed_mps': float(steps[crawling].sum()) / crawl_time
        if crawl_time > 0
        else float('nan'),
        'cycles': cycles,
        'path_per_cycle_m': float(steps[crawling].sum()) / cycles if cycles > 0 else float('nan'),
        'heading_change_rad': float(heading[-1] - heading[0]),
        'end_forward_m': cos0 * dx + sin0 * dy,
        'end_left_m': -sin0 * dx + cos0 * dy,
        'end_heading_rad': float(math.atan2(math.sin(heading[-1]), math.cos(heading[-1]))),
        'crank_hz': float(np.mean(col['crank_hz'][:-1][crawling])) if crawling.any() else 0.0,
    }


def main(argv=None):
    """Print the summary of the CSV named on the command line."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        sys.exit('usage: summarize_run.py RUN.csv')
    s = summarize(read_rows(argv[0]))
    print(f'run: {argv[0]}')
    print(
        f'  {s["samples"]} samples over {s["duration_s"]:.3f} s, crawling for '
        f'{s["crawl_time_s"]:.3f} s at a mean crank frequency of {s["crank_hz"]:.2f} Hz'
    )
    print(
        f'  path length: {s["path_length_m"] * 1000:.1f} mm '
        f'(straight-line displacement {s["displacement_m"] * 1000:.1f} mm)'
    )
    print(
        f'  speed while crawling: {s["crawl_speed_mps"] * 1000:.2f} mm/s along the path, '
        f'{s["path_per_cycle_m"] * 1000:.2f} mm per crank cycle ({s["cycles"]:.1f} cycles)'
    )
    print(f'  heading change: {math.degrees(s["heading_change_rad"]):+.1f} deg (unwrapped)')
    print(
        f'  ended {s["end_forward_m"] * 1000:.1f} mm forward and {s["end_left_m"] * 1000:.1f} '
        f'mm left of the start, heading {math.degrees(s["end_heading_rad"]):+.1f} deg'
    )


if __name__ == '__main__':
    main()
