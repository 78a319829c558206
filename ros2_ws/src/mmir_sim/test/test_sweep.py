"""Design sweeps: the grid syntax, a design point's model, the measures, the files, one worker
or two giving the same table, and bad input as one line."""

import csv
import subprocess
import sys

import numpy as np
import pytest

from mmir_description.params import ParameterError
from mmir_sim.model import CommandSchedule, average_forward_velocity, simulate
from mmir_sim.model import layout as L
from mmir_sim.model.metrics import average_path_velocity
from mmir_sim.sweep.grid import combinations, design_effects, design_params, parse_axis
from mmir_sim.sweep.measure import SweepSetup, measure_point
from mmir_sim.sweep.table import write_parquet


def test_a_range_includes_its_stop_and_rounds_the_steps():
    axis = parse_axis('coupler_length_m=0.03:0.06:0.005')
    assert axis.values == (0.03, 0.035, 0.04, 0.045, 0.05, 0.055, 0.06)
    assert parse_axis('crank_hz=1:6:0.5').values[-1] == 6.0
    assert parse_axis('mass_split.front_fraction=0.45,0.5').values == (0.45, 0.5)
    assert parse_axis('mass_split.front_fraction=0.45,0.5').unit == '1'
    points = combinations(
        [parse_axis('crank_hz=2,4'), parse_axis('mu_B=1,1.5')], ['carpet', 'floor_tiles']
    )
    assert len(points) == 8 and points[1] == {'surface': 'carpet', 'crank_hz': 2.0, 'mu_B': 1.5}


@pytest.mark.parametrize(
    'text, message',
    [
        ('speed=1:2:1', 'unknown name'),
        ('mass_split.weight=0.4', "mass_split has no parameter 'weight'"),
        ('crank_hz=6:1:1', 'STEP > 0 and STOP >= START'),
        ('crank_hz=1:2', 'START:STOP:STEP'),
        ('crank_hz=1,nan', 'not finite'),
        ('crank_hz=1,1', 'given twice'),
        ('crank_hz', 'expected NAME='),
    ],
)
def test_a_bad_axis_is_named(text, message):
    with pytest.raises(ValueError, match=message):
        parse_axis(text)


def test_a_design_point_sets_the_model_it_names():
    setup = SweepSetup.create('mmir_v2', ['carpet'], [], 2.0)
    base = setup.base['carpet']
    params = design_params(
        base,
        {
            'surface': 'carpet',
            'crank_hz': 8.0,
            'theta_deg': 0.0,
            'stroke_m': 0.03,
            'mass1_kg': 0.25,
            'mu_B': 2.0,
        },
    )
    assert params.crank_radius_m == 0.015 and params.max_crank_hz == 8.0
    assert params.normal1_n == pytest.approx(0.25 * 9.80665)
    assert params.friction[L.CONTACT_2L, L.MU_STATIC_NEG] == 2.0
    assert base.crank_radius_m == 0.012  # the base is left alone
    with pytest.raises(ParameterError, match='coupler_length_m'):
        design_params(base, {'crank_hz': 6.0, 'theta_deg': 0.0, 'coupler_length_m': 0.01})
    effects = design_effects(
        [('viscous_friction', {'mu_per_speed_s_per_m': 0.5})], {'mass_split.front_fraction': 0.45}
    )
    assert [(e.name, e.values) for e in effects][1] == ('mass_split', {'front_fraction': 0.45})
    assert setup.body_length_m == pytest.approx(0.2)  # Table III's 200 mm


def test_the_measures_are_those_of_the_run():
    setup = SweepSetup.create('mmir_v2', ['carpet'], [], 4.0)
    point = {'surface': 'carpet', 'crank_hz': 6.0, 'theta_deg': 0.0}
    row = measure_point(point, setup)
    run = simulate(setup.base['carpet'], CommandSchedule.constant(6.0), 4.0)
    speed = average_path_velocity(run.t, run.poses, np.full(run.t.size, 6.0))
    assert row['speed_m_s'] == speed
    along_x = average_forward_velocity(
        run.t, run.poses[:, 0], run.poses[:, 3], np.full(run.t.size, 6.0)
    )
    assert speed == pytest.approx(along_x, rel=1e-6)  # straight: Table II's measure
    assert row['body_lengths_per_s'] == pytest.approx(speed / 0.2)
    assert row['distance_per_cycle_m'] == pytest.approx(speed / 6.0)
    assert row['slip_back_share_electronics'] > 0.0  # 6 Hz: the front slips back
    slow = measure_point({**point, 'crank_hz': 2.0}, setup)
    assert slow['slip_back_share_electronics'] == 0.0  # 2 Hz: it does not
    assert slow['distance_per_cycle_m'] == pytest.approx(0.024, rel=0.01)  # the stroke
    turning = measure_point({**point, 'theta_deg': 20.0}, setup)
    assert turning['yaw_rate_deg_s'] > 5.0 and abs(row['yaw_rate_deg_s']) < 1e-6
    assert turning['speed_m_s'] > 0.5 * row['speed_m_s']  # progress along the curved path


def test_without_pyarrow_only_the_csv_is_written(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, 'pyarrow', None)
    assert write_parquet([{'a': 1.0}], tmp_path / 'x.parquet') is None
    assert not (tmp_path / 'x.parquet').exists()


def _sweep(out, *extra):
    return subprocess.run(
        [
            sys.executable,
            '-m',
            'mmir_sim.cli',
            'sweep',
            '--vary',
            'crank_hz=3,6',
            '--vary',
            'mass_split.front_fraction=0.45:0.55:0.05',
            '--duration',
            '3',
            '--out',
            str(out),
            '--quiet',
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_sweep_writes_table_plots_and_page_the_same_on_one_and_two_workers(tmp_path):
    tables = []
    for workers in ('1', '2'):
        done = _sweep(
            tmp_path / workers,
            '--workers',
            workers,
            '--surface',
            'carpet',
            'floor_tiles',
            '--theta-deg',
            '5',
        )
        assert done.returncode == 0, done.stderr
        assert f'{workers} worker(s)' in done.stdout and 'fastest: ' in done.stdout
        tables.append((tmp_path / workers / 'sweep.csv').read_text())
    assert tables[0] == tables[1]
    rows = list(csv.DictReader(tables[0].splitlines()))
    assert len(rows) == 2 * 2 * 3
    assert list(rows[0])[:3] == ['surface', 'crank_hz', 'mass_split.front_fraction']
    assert 'yaw_rate_deg_s' in rows[0]  # steered: the turning rate
    folder = tmp_path / '2'
    for name in (
        'sweep.parquet',
        'heatmap_carpet.png',
        'heatmap_floor_tiles.png',
        'lines_crank_hz.png',
        'lines_mass_split.front_fraction.png',
        'index.html',
    ):
        assert (folder / name).stat().st_size > 0, name
    import pyarrow.parquet as pq

    table = pq.read_table(folder / 'sweep.parquet').to_pylist()
    assert [r['speed_m_s'] for r in table] == [float(r['speed_m_s']) for r in rows]
    page = (folder / 'index.html').read_text()
    assert 'fastest' in page and 'heatmap_carpet.png' in page
    fastest = max(rows, key=lambda r: float(r['speed_m_s']))
    assert f'{float(fastest["speed_m_s"]) * 1000:.1f} mm/s' in done.stdout


@pytest.mark.parametrize(
    'extra, message',
    [
        (['--vary', 'speed=1,2'], '--vary speed: unknown name'),
        (['--vary', 'coupler_length_m=0.005,0.04'], 'coupler_length_m must exceed'),
        (['--vary', 'crank_hz=4,5'], '--vary crank_hz: given more than once'),
        (['--surface', 'ice'], "unknown surface 'ice'"),
        (['--workers', '0'], '--workers must be >= 1'),
    ],
)
def test_bad_input_is_one_line(tmp_path, extra, message):
    done = _sweep(tmp_path, *extra)
    assert done.returncode == 2
    assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / 'sweep.csv').exists()


def test_an_unsteered_sweep_has_no_turning_rate(tmp_path):
    done = _sweep(tmp_path, '--workers', '1')
    assert done.returncode == 0, done.stderr
    header = (tmp_path / 'sweep.csv').read_text().splitlines()[0]
    assert 'yaw_rate_deg_s' not in header and header.startswith('surface,crank_hz,')
