"""Summarize a recorded run: duration, distance travelled, speed, heading change, crank.

Usage: python scripts/summarize_run.py RUN [--robot NAME] [--surface NAME]

RUN is a rosbag2 bag (folder, .mcap or .db3) or an mmir-trajectory-v1 CSV,
read with mmir_bag.reader.read_trajectory (ground-truth or tracked poses).
The robot's position is the midpoint of the two module centres; distance
is the path length of that point, speed the distance over the time the
crank was commanded to run. Problems are one line on stderr, exit 1.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np


def summarize(trajectory) -> dict:
    """Samples, duration (s), path length (m), speed (m/s), heading change (rad), crank Hz."""
    mid_x = 0.5 * (trajectory.x1 + trajectory.x2)
    mid_y = 0.5 * (trajectory.y1 + trajectory.y2)
    path_m = float(np.sum(np.hypot(np.diff(mid_x), np.diff(mid_y))))
    t = trajectory.t
    running = trajectory.crank_hz > 0.0
    driven_s = float(np.sum(np.diff(t)[running[:-1]]))
    heading = np.unwrap(trajectory.phi2)
    return {
        'samples': len(trajectory),
        'duration_s': float(t[-1] - t[0]),
        'driven_s': driven_s,
        'path_m': path_m,
        'speed_m_s': path_m / driven_s if driven_s > 0 else math.nan,
        'heading_change_rad': float(heading[-1] - heading[0]),
        'crank_hz': float(np.mean(trajectory.crank_hz[running])) if running.any() else 0.0,
        'theta_range_rad': (float(trajectory.theta_cmd.min()), float(trajectory.theta_cmd.max())),
    }


def main(argv=None) -> int:
    """Print the summary of the run named on the command line."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('run', help='bag folder, .mcap/.db3 file or mmir-trajectory-v1 CSV')
    parser.add_argument('--robot', help="robot name, if the run's metadata lacks it")
    parser.add_argument('--surface', help="surface name, if the run's metadata lacks it")
    args = parser.parse_args(argv)
    from mmir_bag.reader import read_trajectory
    from mmir_sim.model import TrajectoryError

    metadata = {k: v for k, v in (('robot', args.robot), ('surface', args.surface)) if v}
    try:
        trajectory = read_trajectory(args.run, metadata=metadata)
    except (TrajectoryError, OSError) as error:
        print(f'summarize_run: {error}', file=sys.stderr)
        return 1
    if len(trajectory) < 2:
        print(f'summarize_run: {args.run}: fewer than two poses', file=sys.stderr)
        return 1
    s = summarize(trajectory)
    low, high = (math.degrees(v) for v in s['theta_range_rad'])
    print(f'run: {args.run} ({trajectory.robot} on {trajectory.surface})')
    print(f"  {s['samples']} poses over {s['duration_s']:.2f} s, crank running "
          f"{s['driven_s']:.2f} s at {s['crank_hz']:.2f} Hz on average")
    print(f'  commanded relative angle from {low:+.1f} to {high:+.1f} deg')
    print(f"  path length {s['path_m'] * 1000:.1f} mm, average speed "
          f"{s['speed_m_s'] * 1000:.1f} mm/s while running")
    print(f"  heading change {math.degrees(s['heading_change_rad']):+.1f} deg")
    return 0


if __name__ == '__main__':
    sys.exit(main())
