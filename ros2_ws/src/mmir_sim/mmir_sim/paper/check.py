"""Check the model against the design paper's numbers and write the comparison.

    ros2 run mmir_sim paper_check --out docs/model_vs_paper.md

Every number in the written page is computed here from the model and from
the paper's tables (numbers); nothing is typed in by hand.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from mmir_description.params import load_surface

from ..model import (
    CommandSchedule,
    ModelParameters,
    average_forward_velocity,
    back_slip_percent,
    peak_module_speed,
    simulate,
)
from ..model import layout as L
from .numbers import (
    PAPER_PEAK_SPEED_MM_S,
    PAPER_SLIP_PERCENT,
    ROBOT_COLUMN,
    ROBOT_HZ,
    SIM_V2,
    SURFACES,
    TABLE_II_MM_S,
)


def forward_speed(
    params: ModelParameters,
    crank_hz: float,
    duration_s: float = 10.0,
    effects=(),
    steps_per_sample: int = 4,
) -> float:
    """Average forward velocity (m/s) of a straight run from rest."""
    run = simulate(
        params,
        CommandSchedule.constant(crank_hz),
        duration_s,
        effects=effects,
        steps_per_sample=steps_per_sample,
    )
    return average_forward_velocity(
        run.t, run.poses[:, 0], run.poses[:, 3], np.full(run.t.size, crank_hz)
    )


@dataclass
class SpeedRow:
    """Model speed beside the paper's, one surface."""

    surface: str
    model_mm_s: float
    paper_sim_mm_s: float
    paper_exp_mm_s: float

    @property
    def error_percent(self) -> float:
        """Model minus paper's simulation, % of the paper's (NaN where the paper says 0)."""
        if self.paper_sim_mm_s == 0.0:
            return math.nan
        return 100.0 * (self.model_mm_s - self.paper_sim_mm_s) / self.paper_sim_mm_s


def table_ii(robot: str, duration_s: float = 10.0, configure=None) -> list[SpeedRow]:
    """The model's Table II column for one robot at its maximum crank frequency.

    configure(params, surface) may change the parameters first (friction readings).
    """
    rows = []
    column = ROBOT_COLUMN[robot]
    for surface in SURFACES:
        params = ModelParameters.load(robot, surface)
        if configure:
            configure(params, surface)
        speed = forward_speed(params, ROBOT_HZ[robot], duration_s)
        paper = TABLE_II_MM_S[surface]
        rows.append(SpeedRow(surface, 1000.0 * speed, paper[column], paper[column + 2]))
    return rows


def _set_directional(params: ModelParameters, columns: tuple[int, int], values) -> None:
    forward, backward, transverse = values
    for longitudinal, lateral in ((L.CONTACT_1L, L.CONTACT_1T), (L.CONTACT_2L, L.CONTACT_2T)):
        params.friction[longitudinal, columns] = (forward, backward)
        params.friction[lateral, columns] = (transverse, transverse)


def _kinetic_intercepts(params, surface, switch_speed_m_s=0.0):
    b = load_surface(surface).intercept
    _set_directional(params, [L.MU_KINETIC_POS, L.MU_KINETIC_NEG], (b.F, b.B, b.T))
    params.friction[:, L.STRIBECK_SPEED] = switch_speed_m_s
    params.friction[:, L.STRIBECK_EXPONENT] = 60.0  # a sharp switch at that speed


def _slopes_as_force(params, surface):
    m = load_surface(surface).slope_N_s_per_m
    params.friction[[L.CONTACT_1L, L.CONTACT_2L], L.VISCOUS] = 0.5 * (m.F + m.B)
    params.friction[[L.CONTACT_1T, L.CONTACT_2T], L.VISCOUS] = m.T


# Readings of the paper's friction law (Eqs. 2-5), see docs/model.md.
FRICTION_READINGS = {
    'Coulomb, static mu only (base model)': lambda p, s: None,
    'static to stick, intercepts b while sliding': _kinetic_intercepts,
    'static to stick, b + slopes (N s/m) while sliding': lambda p, s: (
        _kinetic_intercepts(p, s),
        _slopes_as_force(p, s),
    ),
    'static mu + slopes (N s/m) while sliding': _slopes_as_force,
    'Eq. 4 with delta = 0.01 m^2/s^2: b above 0.1 m/s': lambda p, s: _kinetic_intercepts(
        p, s, 0.1
    ),
}


def coupler_scan(lengths_m, duration_s: float = 8.0) -> dict[float, list[SpeedRow]]:
    """Table II for V2 with each coupler length."""

    def with_length(length):
        def configure(params, _surface):
            params.coupler_length_m = length

        return configure

    return {length: table_ii('mmir_v2', duration_s, with_length(length)) for length in lengths_m}


def turning(
    theta_deg: float,
    surface: str = 'carpet',
    crank_hz: float = 6.0,
    duration_s: float = 8.0,
    skip_s: float = 1.0,
) -> dict:
    """Curvature and per-stroke yaw of a run at a constant relative angle.

    Returns curvature (1/m, of the electronics module's path), yaw per
    expansion and per contraction stroke (deg, motor module heading; theta
    is constant, so both modules turn alike), and path speed (m/s).
    """
    params = ModelParameters.load('mmir_v2', surface)
    params.max_theta_rad = math.pi / 2  # the analysis goes past the joint's limit
    run = simulate(params, CommandSchedule.constant(crank_hz, math.radians(theta_deg)), duration_s)
    keep = run.t >= skip_s
    x, y, phi = run.poses[keep, 0], run.poses[keep, 1], run.poses[keep, 2]
    path = np.sum(np.hypot(np.diff(x), np.diff(y)))
    curvature = (phi[-1] - phi[0]) / path if path > 0 else math.nan
    # Strokes start at psi = k pi: contraction (K falls) for psi in (0, pi), expansion after.
    period = 1.0 / crank_hz
    starts = np.arange(math.ceil(skip_s / period) * period, duration_s - period, period)
    heading = lambda t: np.interp(t, run.t, run.poses[:, 5])  # noqa: E731
    contraction = heading(starts + period / 2) - heading(starts)
    expansion = heading(starts + period) - heading(starts + period / 2)
    return {
        'theta_deg': theta_deg,
        'curvature_per_m': float(curvature),
        'yaw_expansion_deg': float(np.degrees(expansion.mean())),
        'yaw_contraction_deg': float(np.degrees(contraction.mean())),
        'path_speed_m_s': float(path / (run.t[-1] - skip_s)),
    }


def quasi_static_bounds(surface: str = 'carpet') -> tuple[float, float]:
    """Section 5's per-stroke left-turn bounds (deg).

    The expansion stroke turns left while theta < atan(mu_T/mu_F), the
    contraction stroke while theta > atan(mu_T/mu_B) (equal masses).
    """
    mu = load_surface(surface).static
    return math.degrees(math.atan(mu.T / mu.F)), math.degrees(math.atan(mu.T / mu.B))


def model_bounds(surface: str = 'carpet') -> tuple[float, float]:
    """The model's angles (deg) at which each stroke's yaw changes sign.

    The same quantities as quasi_static_bounds, found by root finding on the
    simulated yaw per stroke, bracketed around the quasi-static values.
    """
    expansion_qs, contraction_qs = quasi_static_bounds(surface)

    def root(key, guess):
        def yaw(theta):
            return turning(theta, surface, duration_s=4.0)[key]

        return brentq(yaw, 2.0, min(guess + 25.0, 89.0), xtol=0.05)

    return root('yaw_expansion_deg', expansion_qs), root('yaw_contraction_deg', contraction_qs)


def slip_figures(
    crank_hz: float, surface: str = 'carpet', duration_s: float = 6.0, skip_s: float = 1.0
) -> dict:
    """Peak module speed and each module's backward slip peak (% of its forward peak)."""
    params = ModelParameters.load('mmir_v2', surface)
    run = simulate(params, CommandSchedule.constant(crank_hz), duration_s)
    electronics, motor = back_slip_percent(run.velocities, run.t, skip_s)
    return {
        'peak_speed_m_s': peak_module_speed(run.velocities, run.t, skip_s),
        'electronics_slip_percent': electronics,
        'motor_slip_percent': motor,
    }


def convergence(
    surfaces=SURFACES, steps=(1, 2, 4, 8, 16), duration_s: float = 6.0
) -> dict[str, list[float]]:
    """V2 6 Hz speed (m/s) per surface for each number of steps per 5 ms sample."""
    return {
        s: [
            forward_speed(ModelParameters.load('mmir_v2', s), 6.0, duration_s, steps_per_sample=n)
            for n in steps
        ]
        for s in surfaces
    }


# --------------------------------------------------------------------------- report


def _fmt(value: float, digits: int = 1) -> str:
    return (
        '-'
        if value is None or (isinstance(value, float) and math.isnan(value))
        else f'{value:.{digits}f}'
    )


def _speed_table(rows: list[SpeedRow]) -> list[str]:
    lines = [
        '| surface | model (mm/s) | paper sim (mm/s) | model vs paper sim | paper exp (mm/s) |',
        '|---|---|---|---|---|',
    ]
    for r in rows:
        err = r.error_percent
        lines.append(
            f'| {r.surface} | {r.model_mm_s:.1f} | {r.paper_sim_mm_s:.1f} | '
            f'{"-" if math.isnan(err) else f"{err:+.1f} %"} | {r.paper_exp_mm_s:.1f} |'
        )
    return lines


def _verdict(rows: list[SpeedRow]) -> str:
    errors = [abs(r.error_percent) for r in rows if not math.isnan(r.error_percent)]
    zero = [r for r in rows if r.paper_sim_mm_s == 0.0]
    within10 = sum(e <= 10.0 for e in errors) + sum(r.model_mm_s < 5.0 for r in zero)
    return (
        f'{within10} of {len(rows)} surfaces within 10 % (aluminium counts when under '
        f'5 mm/s), largest error {max(errors):.1f} %.'
    )


def build_report(duration_s: float = 10.0) -> str:
    """The markdown page comparing the model with the paper."""
    out = [
        '# The model beside the paper',
        '',
        'Generated by `ros2 run mmir_sim paper_check --out docs/model_vs_paper.md` from the '
        "model and the paper's tables; do not edit by hand. Average forward velocity: the "
        'midpoint of the modules over whole crank cycles after 1 s of start-up.',
        '',
    ]
    for robot, title in (
        ('mmir_v2', 'MMIR V2 at 6 Hz (Table II)'),
        ('mmir_v1', 'MMIR V1 at 1 Hz (Table II)'),
    ):
        rows = table_ii(robot, duration_s)
        out += [f'## {title}', '', *_speed_table(rows), '', _verdict(rows), '']
    out += [
        '## Readings of the friction law (V2, 6 Hz)',
        '',
        '| reading | ' + ' | '.join(SURFACES) + ' | largest error |',
        '|---|' + '---|' * (len(SURFACES) + 1),
    ]
    for name, configure in FRICTION_READINGS.items():
        rows = table_ii('mmir_v2', duration_s, configure)
        errors = [abs(r.error_percent) for r in rows if not math.isnan(r.error_percent)]
        out.append(
            f'| {name} | '
            + ' | '.join(f'{r.model_mm_s:.1f}' for r in rows)
            + f' | {max(errors):.1f} % |'
        )
    out.append(
        '| paper, simulated | '
        + ' | '.join(f'{TABLE_II_MM_S[s][SIM_V2]:.1f}' for s in SURFACES)
        + ' | |'
    )
    out += [
        '',
        '## Coupler length (V2, 6 Hz, base model)',
        '',
        '| coupler (mm) | ' + ' | '.join(SURFACES) + ' | within 10 % | largest error |',
        '|---|' + '---|' * (len(SURFACES) + 2),
    ]
    for length, rows in coupler_scan(
        (0.030, 0.040, 0.043, 0.044, 0.046, 0.050, 0.060), duration_s
    ).items():
        errors = [abs(r.error_percent) for r in rows if not math.isnan(r.error_percent)]
        out.append(
            f'| {length * 1000:.0f} | '
            + ' | '.join(f'{r.model_mm_s:.1f} ({_fmt(r.error_percent, 0)} %)' for r in rows)
            + f' | {sum(e <= 10 for e in errors)} of 5 | {max(errors):.1f} % |'
        )
    expansion_bound, contraction_bound = quasi_static_bounds('carpet')
    out += [
        '',
        '## Steering on carpet at 6 Hz (Fig. 9)',
        '',
        '| theta (deg) | curvature (1/m) | radius (m) | path speed (mm/s) |',
        '|---|---|---|---|',
    ]
    for theta in (0.0, 15.0, -15.0, 30.0, -30.0):
        turn = turning(theta)
        k = turn['curvature_per_m']
        radius = '-' if abs(k) < 1e-6 else f'{1.0 / k:.3f}'
        speed = turn['path_speed_m_s'] * 1000
        out.append(f'| {theta:+.0f} | {k:+.3f} | {radius} | {speed:.1f} |')
    out += [
        '',
        f'Section 5 (quasi-static, equal masses): the expansion stroke turns left while '
        f'theta < atan(mu_T/mu_F) = {expansion_bound:.1f} deg, the contraction stroke while '
        f"theta > atan(mu_T/mu_B) = {contraction_bound:.1f} deg. The model's yaw per stroke "
        '(beyond 45 deg the servo could not go; the analysis lifts that limit):',
        '',
        '| theta (deg) | yaw per expansion (deg) | Section 5 says '
        '| yaw per contraction (deg) | Section 5 says |',
        '|---|---|---|---|---|',
    ]
    for theta in (
        contraction_bound - 8.0,
        contraction_bound + 8.0,
        expansion_bound - 8.0,
        expansion_bound + 8.0,
    ):
        turn = turning(theta)
        exp_left = 'left' if theta < expansion_bound else 'right'
        con_left = 'left' if theta > contraction_bound else 'right'
        out.append(
            f'| {theta:.1f} | {turn["yaw_expansion_deg"]:+.3f} | {exp_left} | '
            f'{turn["yaw_contraction_deg"]:+.3f} | {con_left} |'
        )
    model_expansion, model_contraction = model_bounds('carpet')
    out += [
        '',
        f'In the model the expansion stroke stops turning left at theta = '
        f'{model_expansion:.1f} deg ({model_expansion - expansion_bound:+.1f} deg from '
        f'Section 5) and the contraction stroke starts turning left at theta = '
        f'{model_contraction:.1f} deg ({model_contraction - contraction_bound:+.1f} deg). '
        'Section 5 balances limiting friction forces on a sliding and an anchored module; '
        'the model resolves stick, slip and inertia through each stroke.',
    ]
    out += [
        '',
        '## Module speeds and slip on carpet (Figs. 7, 8)',
        '',
        '| crank (Hz) | peak module speed (mm/s) | paper (mm/s) '
        '| electronics slip (% of peak) | paper | motor slip | paper |',
        '|---|---|---|---|---|---|---|',
    ]
    for hz in (2.0, 6.0):
        fig = slip_figures(hz)
        paper_e, paper_m = PAPER_SLIP_PERCENT[hz]
        out.append(
            f'| {hz:.0f} | {fig["peak_speed_m_s"] * 1000:.0f} | '
            f'{PAPER_PEAK_SPEED_MM_S[hz]:.0f} | {fig["electronics_slip_percent"]:.2f} | '
            f'{paper_e} | {fig["motor_slip_percent"]:.2f} | {paper_m} |'
        )
    steps = (1, 2, 4, 8, 16)
    out += [
        '',
        '## Step-size convergence (V2, 6 Hz)',
        '',
        '| surface | '
        + ' | '.join(f'h = {5.0 / n:.3g} ms' for n in steps)
        + ' | change from the default 1.25 ms to 0.625 ms |',
        '|---|' + '---|' * (len(steps) + 1),
    ]
    for surface, speeds in convergence(steps=steps).items():
        change = 100.0 * (speeds[3] - speeds[2]) / speeds[2]
        out.append(
            f'| {surface} | '
            + ' | '.join(f'{v * 1000:.3f}' for v in speeds)
            + f' | {change:+.3f} % |'
        )
    return '\n'.join(out) + '\n'


def main(argv: list[str] | None = None) -> int:
    """Write the comparison page (or print it)."""
    parser = argparse.ArgumentParser(prog='paper_check', description=__doc__.split('\n')[0])
    parser.add_argument('--out', help='markdown file to write (default: print)')
    parser.add_argument('--duration', type=float, default=10.0, help='run length (s)')
    args = parser.parse_args(argv)
    write_page(build_report(args.duration), args.out)
    return 0


def write_page(text: str, out: str | None) -> None:
    """Write a generated page to out and say so, or print it when out is None."""
    if out:
        with open(out, 'w', encoding='utf-8') as stream:
            stream.write(text)
        print(f'wrote {out}')
    else:
        sys.stdout.write(text)


if __name__ == '__main__':
    sys.exit(main())
