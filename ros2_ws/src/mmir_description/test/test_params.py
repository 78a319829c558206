"""The parameter loader: valid data loads, bad data is a clear error naming file and key."""

import math
import shutil
from pathlib import Path

import pytest
import yaml

from mmir_description.params import (
    ParameterError,
    data_dir,
    load_robot,
    load_surface,
    robot_names,
    surface_names,
)

PAPER_SURFACES = {
    'anodized_aluminum',
    'floor_tiles',
    'polished_wood',
    'carpet',
    'composite_wood',
    'concrete_brick',
}


def test_robots_and_surfaces_load():
    assert {'mmir_v1', 'mmir_v2'} <= set(robot_names())
    assert set(surface_names()) == PAPER_SURFACES
    v2 = load_robot('mmir_v2')
    assert v2.electronics.mass_kg == 0.195 and v2.slider_crank.stroke_m == pytest.approx(0.024)
    assert v2.servo.max_speed_rad_s == pytest.approx(math.radians(460))
    assert v2.dc_motor.no_load_speed_rad_s == pytest.approx(450 * 2 * math.pi / 60)
    assert load_robot('mmir_v1').servo is None and load_robot('mmir_v1').max_theta_rad == 0.0
    carpet = load_surface('carpet')
    assert (carpet.static.F, carpet.static.T, carpet.static.B) == (0.51, 0.97, 1.46)
    assert carpet.static.B_std == 0.08 and carpet.slope_N_s_per_m.F == 4.3


def test_surfaces_match_the_paper_tables():
    # shared/ lies beside the repository (on CI too)
    tables = Path(__file__).resolve().parents[5] / 'shared' / 'paper' / 'tables.yaml'
    if not tables.exists():
        pytest.skip('shared/paper/tables.yaml is not beside the repository')
    table = yaml.safe_load(tables.read_text())['table_I_friction']
    for name, row in table.items():
        surface = load_surface(name)
        for d in 'FTB':
            assert [getattr(surface.static, d), getattr(surface.static, d + '_std')] == row[
                f'mu_{d}'
            ]
            assert [getattr(surface.intercept, d), getattr(surface.intercept, d + '_std')] == row[
                f'b_{d}'
            ]
            assert [
                getattr(surface.slope_N_s_per_m, d),
                getattr(surface.slope_N_s_per_m, d + '_std'),
            ] == row[f'm_{d}']


def _robot_copy(tmp_path, edit):
    source = data_dir() / 'robots' / 'mmir_v2.yaml'
    data = yaml.safe_load(source.read_text())
    edit(data)
    path = tmp_path / 'robot.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    'edit, key, problem',
    [
        (lambda d: d['modules']['motor'].pop('mass_kg'), 'modules.motor.mass_kg', 'missing key'),
        (
            lambda d: d['modules']['electronics'].update(mass_kg=-0.1),
            'modules.electronics.mass_kg',
            'must be > 0',
        ),
        (
            lambda d: d['slider_crank'].update(crank_radius_m=float('nan')),
            'slider_crank.crank_radius_m',
            'finite',
        ),
        (
            lambda d: d['slider_crank'].update(coupler_length_m=0.01),
            'slider_crank.coupler_length_m',
            'longer than crank_radius_m',
        ),
        (lambda d: d['imu'].update(xyz_m=[0, 0]), 'imu.xyz_m', 'list of 3'),
        (lambda d: d.update(format='other'), 'format', 'expected'),
    ],
)
def test_bad_robot_files(tmp_path, edit, key, problem):
    path = _robot_copy(tmp_path, edit)
    with pytest.raises(ParameterError) as error:
        load_robot(path)
    message = str(error.value)
    assert message.startswith(f'{path}: {key}: ') and problem in message
    assert '\n' not in message


def test_unknown_names_list_the_known_ones():
    with pytest.raises(ParameterError, match=r"unknown surface 'ice'.*carpet"):
        load_surface('ice')
    with pytest.raises(ParameterError, match=r"unknown robot 'mmir_v9'.*mmir_v2"):
        load_robot('mmir_v9')


def test_bad_surface_file(tmp_path):
    target = tmp_path / 'surfaces.yaml'
    shutil.copy(data_dir() / 'surfaces.yaml', target)
    data = yaml.safe_load(target.read_text())
    data['surfaces']['carpet']['static']['B'] = [float('nan'), 0.1]
    target.write_text(yaml.safe_dump(data))
    with pytest.raises(ParameterError, match=r'surfaces\.carpet\.static\.B: must be finite'):
        load_surface('carpet', target)
    target.write_text('surfaces: [unclosed\n')
    with pytest.raises(ParameterError, match='not valid YAML'):
        load_surface('carpet', target)
