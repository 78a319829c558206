"""The command curve tables mmir_description ships are what the model gives (as for the URDF)."""

from pathlib import Path

import pytest

from mmir_sim.cli import main

TABLES = sorted(
    (Path(__file__).resolve().parents[2] / 'mmir_description' / 'config' / 'command_curves').glob(
        '*.yaml'
    )
)


def test_there_is_a_table_for_every_robot():
    robots = sorted(p.stem for p in TABLES[0].parents[1].glob('robots/*.yaml'))
    assert [p.stem for p in TABLES] == robots


@pytest.mark.parametrize('table', TABLES, ids=lambda p: p.stem)
def test_checked_in_table_matches_the_model(table, capsys):
    assert main(['curves', '--robot', table.stem, '--check', str(table)]) == 0, (
        capsys.readouterr().err
    )


def test_a_table_that_differs_from_the_model_fails_the_check(tmp_path, capsys):
    table = next(p for p in TABLES if p.stem == 'mmir_v2')
    text = table.read_text(encoding='utf-8')
    changed = tmp_path / 'mmir_v2.yaml'
    start = text.index('  carpet:')
    speed = text.index('speed_m_s: [0, ', start) + len('speed_m_s: [0, ')
    end = text.index(',', speed)
    value = float(text[speed:end])
    changed.write_text(text[:speed] + f'{value * 1.01:.6g}' + text[end:], encoding='utf-8')
    assert (
        main(['curves', '--robot', 'mmir_v2', '--surface', 'carpet', '--check', str(changed)]) == 1
    )
    err = capsys.readouterr().err
    assert 'surfaces.carpet: speed.speed_m_s[1]' in err and '--out' in err


def test_the_speed_curve_counts_progress_along_a_curving_straight_run():
    from mmir_sim.model import ModelParameters, create_effect
    from mmir_sim.model.gait_map import speed_curve

    params = ModelParameters.load('mmir_v2', 'carpet')
    straight = speed_curve(params).speed_for(6.0)
    offset = speed_curve(params, [create_effect('servo_misalignment', offset_deg=2.0)])
    # A 2 deg servo offset bends the "straight" run; along x the speed came out 4.5 % short.
    assert offset.speed_for(6.0) == pytest.approx(straight, rel=0.01)
