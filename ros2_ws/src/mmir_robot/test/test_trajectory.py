"""The mmir-trajectory-v1 format's checks: one line naming the file and the problem."""

import numpy as np
import pytest

from mmir_robot.trajectory import (
    COLUMNS,
    LIMITS,
    Trajectory,
    TrajectoryError,
    read_trajectory_csv,
    write_trajectory_csv,
)

HEADER = (
    '# format: mmir-trajectory-v1\n# robot: mmir_v2\n# surface: carpet\n'
    + ','.join(COLUMNS)
    + '\n'
)
ROWS = ['0,0.056,0,0,0,0,0,6,0', '0.005,0.0561,0,0,0,0,0,6,0', '0.01,0.0562,0,0,0,0,0,6,0']


def test_a_utf8_byte_order_mark_is_not_part_of_the_first_column(tmp_path):
    path = tmp_path / 'bom.csv'
    path.write_bytes('\ufeff'.encode() + (HEADER + '\n'.join(ROWS) + '\n').encode())
    run = read_trajectory_csv(path)
    assert len(run) == 3 and run.metadata['robot'] == 'mmir_v2'


def test_a_file_without_metadata_but_with_a_bom_names_the_real_problem(tmp_path):
    path = tmp_path / 'bom.csv'
    path.write_bytes(('\ufeff' + ','.join(COLUMNS) + '\n' + '\n'.join(ROWS) + '\n').encode())
    with pytest.raises(TrajectoryError, match='format is None') as error:
        read_trajectory_csv(path)
    assert 'missing column' not in str(error.value)


@pytest.mark.parametrize(
    'column, value',
    [('x1', '1e308'), ('crank_hz', '1e9'), ('theta_cmd', '-7'), ('phi2', '-1e300')],
)
def test_values_beyond_the_limits_are_refused_by_column_and_sample(tmp_path, column, value):
    cells = ROWS[1].split(',')
    cells[COLUMNS.index(column)] = value
    path = tmp_path / 'huge.csv'
    path.write_text(HEADER + '\n'.join([ROWS[0], ','.join(cells), ROWS[2]]) + '\n')
    with pytest.raises(TrajectoryError) as error:
        read_trajectory_csv(path)
    text = str(error.value)
    low, high = LIMITS[column]
    assert text == (
        f'{path}: column {column}, sample 2: {float(value):g} outside [{low:g}, {high:g}]'
    )


def test_written_and_read_back(tmp_path):
    t = np.arange(4) * 0.005
    zeros = np.zeros(4)
    run = Trajectory(
        t,
        zeros + 0.056,
        zeros,
        zeros,
        zeros,
        zeros,
        zeros,
        zeros + 6.0,
        zeros,
        metadata={'robot': 'mmir_v2', 'surface': 'carpet'},
    )
    write_trajectory_csv(run, tmp_path / 'run.csv')
    back = read_trajectory_csv(tmp_path / 'run.csv')
    assert np.array_equal(back.t, t) and back.metadata['surface'] == 'carpet'
