"""Summarize an mmir-trajectory-v1 CSV run: duration, distance travelled, speed, heading change.

Usage: python scripts/summarize_run.py RUN.csv

The robot's position is the midpoint of the two module centres; distance is the straight-line
displacement of that point from the first to the last row.
"""

import csv
import math
import sys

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
    """Duration (s), displacement (m), average speed (m/s), heading change (rad), mean Hz."""
    xs = [(r['x1'] + r['x2']) / 2 for r in rows]
    ys = [(r['y1'] + r['y2']) / 2 for r in rows]
    duration = rows[-1]['t'] - rows[0]['t']
    displacement = math.hypot(xs[-1] - xs[0], ys[-1] - ys[0])
    dphi = rows[-1]['phi1'] - rows[0]['phi1']
    heading = math.atan2(math.sin(dphi), math.cos(dphi))
    return {
        'samples': len(rows),
        'duration_s': duration,
        'displacement_m': displacement,
        'speed_mps': displacement / duration if duration > 0 else float('nan'),
        'heading_change_rad': heading,
        'crank_hz': sum(r['crank_hz'] for r in rows) / len(rows),
    }


def main(argv=None):
    """Print the summary of the CSV named on the command line."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        sys.exit('usage: summarize_run.py RUN.csv')
    s = summarize(read_rows(argv[0]))
    print(f'run: {argv[0]}')
    print(f"  {s['samples']} samples over {s['duration_s']:.3f} s")
    print(f"  mean crank frequency: {s['crank_hz']:.2f} Hz")
    print(f"  distance travelled: {s['displacement_m'] * 1000:.1f} mm")
    print(f"  average speed: {s['speed_mps'] * 1000:.2f} mm/s")
    print(f"  heading change: {math.degrees(s['heading_change_rad']):.2f} deg")


if __name__ == '__main__':
    main()
