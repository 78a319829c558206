"""Slip estimation against ground truth: per-cycle backward slip of each module, RMS error.

MMIR V2 crawls straight on the dynamic model (tools/testing/mmir_model_rig.py: the simulator's
IMU noise, here with a 0.01 rad/s z gyro bias) at each surface and crank frequency asked for;
mmir_control.slip.SlipEstimator sees only the IMU samples and the 50 Hz gait state. Prints, per
run, the true mean slips, the RMS error of each module's slip and of the distance per cycle,
the estimator's own 1-sigma figure, invalid cycles, and the estimator's time per IMU sample.
Target: RMS error <= 1 mm at 6 Hz on carpet and polished wood. --loss-pct drops IMU samples
at random, as a lossy Wi-Fi link does (one sample per telemetry frame).

    source env.sh && python bench/bench_slip.py [--surfaces S ...] [--hz F ...] [--seconds T]
        [--loss-pct P]
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tools' / 'testing'))

from mmir_control.slip import SlipEstimator
from mmir_model_rig import ModelRig

SKIP_S = 2.0  # start-up left out


def run(
    surface: str,
    crank_hz: float,
    seconds: float,
    gyro_bias: float,
    seed: int,
    effects: dict | None,
    loss: float = 0.0,
) -> dict:
    """One straight run; the figures of its cycles after the start-up."""
    rig = ModelRig(surface, gyro_bias=(0.0, 0.0, gyro_bias), seed=seed, effects=effects)
    lost = np.random.default_rng(seed + 1000).random(rig.samples(seconds) + 1000) < loss
    estimator = SlipEstimator()
    truth, estimates, busy = [], [], 0.0
    for k in range(rig.samples(max(seconds, SKIP_S + 3.0 / crank_hz))):
        sample = rig.step(crank_hz, 0.0)
        truth += sample.cycles
        start = time.perf_counter()
        if sample.crank:
            estimator.add_crank(sample.t_s, *sample.crank)
        if not lost[k]:
            estimates += estimator.add_imu(sample.t_s, float(sample.accel[0]), rig.accel_variance)
        busy += time.perf_counter() - start
    rows, invalid = [], 0
    for estimate in estimates:
        match = [c for c in truth if abs(c.t_end_s - estimate.t_end_s) < 0.006]
        if not match or estimate.t_start_s < SKIP_S:
            continue
        if not estimate.valid:
            invalid += 1
            continue
        cycle = match[0]
        rows.append(
            (
                cycle.module1_slip_m,
                cycle.module2_slip_m,
                cycle.distance_m,
                estimate.module1_slip_m - cycle.module1_slip_m,
                estimate.module2_slip_m - cycle.module2_slip_m,
                estimate.distance_m - cycle.distance_m,
                estimate.slip_stddev_m,
            )
        )
    data = np.array(rows) if rows else np.full((1, 7), np.nan)
    rms = np.sqrt(np.mean(data[:, 3:6] ** 2, axis=0))
    return {
        'cycles': len(rows),
        'invalid': invalid,
        'slip1': data[:, 0].mean(),
        'slip2': data[:, 1].mean(),
        'distance': data[:, 2].mean(),
        'rms1': rms[0],
        'rms2': rms[1],
        'rms_distance': rms[2],
        'sigma': data[:, 6].mean(),
        'us_per_sample': 1e6 * busy / rig.samples(seconds),
    }


def main() -> None:
    """Run every surface and frequency asked for; print one line each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--surfaces', nargs='+', default=['carpet', 'polished_wood'])
    parser.add_argument('--hz', nargs='+', type=float, default=[6.0])
    parser.add_argument('--seconds', type=float, default=20.0)
    parser.add_argument('--gyro-bias', type=float, default=0.01, help='z gyro bias, rad/s')
    parser.add_argument(
        '--mass-split',
        type=float,
        default=None,
        help='front mass fraction (mass_split effect), e.g. 0.45',
    )
    parser.add_argument('--loss-pct', type=float, default=0.0, help='IMU samples lost, %%')
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args()
    effects = (
        {'mass_split': {'front_fraction': args.mass_split}}
        if args.mass_split is not None
        else None
    )
    print(
        f'straight runs of {args.seconds:g} s, cycles after {SKIP_S:g} s; IMU as the '
        f'simulator (accel 0.002 m/s^2/sqrt(Hz)), z gyro bias {args.gyro_bias:g} rad/s'
        + (f', mass split {args.mass_split:g}' if effects else '')
        + (f', {args.loss_pct:g} % of IMU samples lost' if args.loss_pct else '')
    )
    print(
        f'{"surface":18s} {"Hz":>4s} {"cycles":>6s} {"inval":>5s} {"true slip1":>10s} '
        f'{"slip2":>6s} {"d/cycle":>7s} | {"RMS err1":>8s} {"err2":>6s} {"d err":>6s} '
        f'{"1-sigma":>7s} (mm) {"us/sample":>9s}'
    )
    for surface in args.surfaces:
        for crank_hz in args.hz:
            r = run(
                surface,
                crank_hz,
                args.seconds,
                args.gyro_bias,
                args.seed,
                effects,
                args.loss_pct / 100.0,
            )
            mm = {
                k: 1e3 * r[k]
                for k in ('slip1', 'slip2', 'distance', 'rms1', 'rms2', 'rms_distance', 'sigma')
            }
            print(
                f'{surface:18s} {crank_hz:4.1f} {r["cycles"]:6d} {r["invalid"]:5d} '
                f'{mm["slip1"]:10.2f} {mm["slip2"]:6.2f} {mm["distance"]:7.2f} | '
                f'{mm["rms1"]:8.3f} {mm["rms2"]:6.3f} {mm["rms_distance"]:6.3f} '
                f'{mm["sigma"]:7.3f}      {r["us_per_sample"]:9.1f}',
                flush=True,
            )


if __name__ == '__main__':
    main()
