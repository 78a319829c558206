"""``ros2 run mmir_bag bag_to_csv BAG OUT.csv``: a recorded run as an mmir-trajectory-v1 CSV.

The poses and commands of the bag (see ``mmir_bag.reader``) at the pose times; the IMU is not
part of the CSV format. ``--robot``/``--surface`` supply or override the bag's names.
"""

from __future__ import annotations

import argparse
import sys

from mmir_bag.reader import POSE_SOURCES, read_trajectory
from mmir_robot.trajectory import TrajectoryError, write_trajectory_csv


def main(args=None):
    """Convert; exit status 1 with one error line naming the file on bad input."""
    parser = argparse.ArgumentParser(
        prog='ros2 run mmir_bag bag_to_csv',
        description='Write a bag (or trajectory CSV) as an mmir-trajectory-v1 CSV file.',
    )
    parser.add_argument('bag', help='bag folder, .mcap/.db3 file in one, or .csv file')
    parser.add_argument('out', help='CSV file to write')
    parser.add_argument('--robot', help="robot name (overrides the bag's)")
    parser.add_argument('--surface', help="surface name (overrides the bag's)")
    parser.add_argument(
        '--poses',
        choices=POSE_SOURCES,
        default='auto',
        help='pose source: ground truth or the tracking topics (default auto)',
    )
    options = parser.parse_args(args)
    overrides = {k: v for k, v in (('robot', options.robot), ('surface', options.surface)) if v}
    try:
        trajectory = read_trajectory(options.bag, metadata=overrides, poses=options.poses)
        write_trajectory_csv(trajectory, options.out)
    except TrajectoryError as error:
        print(f'bag_to_csv: error: {error}', file=sys.stderr)
        return 1
    except OSError as error:
        print(f'bag_to_csv: error: {options.out}: cannot write: {error.strerror}', file=sys.stderr)
        return 1
    print(
        f'{options.out}: {len(trajectory)} samples, {trajectory.t[-1]:.3f} s, '
        f'robot {trajectory.robot}, surface {trajectory.surface}'
    )
    return 0


if __name__ == '__main__':
    sys.exit(main())
