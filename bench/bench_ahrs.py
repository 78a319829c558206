"""Heading error of mmir_ahrs against naive gyro integration on the same simulated run.

The dynamic model (mmir_sim.model) drives MMIR V2 on carpet: 3 s at rest, then 60 s at 6 Hz
with theta alternating +30 / -30 deg every 5 s. A cheap IMU (mmir_ahrs.synthetic.CheapImu:
z gyro bias 0.01 rad/s, magnetometer noise 1.5 uT) gives the samples. Prints RMS, worst and
drift of the heading error for: the filter with the magnetometer, without it, and the raw z
rate integrated from the true initial heading. Also the filter's time per IMU sample.

    source env.sh && python bench/bench_ahrs.py [--seed N]
"""

import argparse
import math
import time

import numpy as np

from mmir_ahrs.evaluation import heading_errors, naive_gyro_yaw, run_filter
from mmir_ahrs.filter import AhrsConfig, AhrsFilter
from mmir_ahrs.synthetic import CheapImu
from mmir_sim.model import CommandSchedule, ModelParameters, imu_signals, simulate

REST_S, RUN_S, TURN_S = 3.0, 60.0, 5.0
YAW0 = math.radians(40.0)


def main() -> None:
    """Simulate the run, filter it three ways, print the errors."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args()
    params = ModelParameters.load('mmir_v2', 'carpet')
    turns = REST_S + np.arange(0.0, RUN_S, TURN_S)
    theta = np.radians(30.0) * np.where(np.arange(turns.size) % 2 == 0, 1.0, -1.0)
    schedule = CommandSchedule(
        np.concatenate([[0.0, REST_S - 1e-3], np.repeat(turns, 2)[1:]]),
        np.concatenate([[0.0, 0.0], np.full(2 * turns.size - 1, 6.0)]),
        np.concatenate([[0.0, 0.0], np.repeat(theta, 2)[:-1]]),
    )
    sim = simulate(params, schedule, REST_S + RUN_S)
    force, rate = imu_signals(sim.t, sim.poses[:, :3], sim.velocities[:, :3])
    t, truth = sim.t, sim.poses[:, 2] + YAW0
    imu = CheapImu(mag_noise_t=1.5e-6)
    accel, gyro, mag_t, mag = imu.readings(t, truth, force, rate, seed=args.seed)
    moving = t >= REST_S
    print(
        f'run: {RUN_S:g} s at 6 Hz, theta +/-30 deg every {TURN_S:g} s after {REST_S:g} s '
        f'at rest; gyro bias z {imu.gyro_bias_rad_s[2]} rad/s, mag noise '
        f'{imu.mag_noise_t * 1e6:g} uT, seed {args.seed}'
    )
    for label, use_mag, offset in (
        ('ahrs with magnetometer', True, 0.0),
        ('ahrs without magnetometer', False, -YAW0),
    ):
        ahrs = AhrsFilter(AhrsConfig(use_mag=use_mag, mag_noise_t=imu.mag_noise_t))
        start = time.perf_counter()
        out = run_filter(
            ahrs, t, accel, gyro, mag_t if use_mag else None, mag if use_mag else None
        )
        per_sample_us = (time.perf_counter() - start) / t.size * 1e6
        errors = heading_errors(t[moving], out.yaw_rad[moving], truth[moving], offset)
        print(
            f'{label:28s} {errors.describe()}  (bias z {out.gyro_bias_z[-1]:.4f} rad/s, '
            f'{per_sample_us:.0f} us/sample)'
        )
    naive = heading_errors(t[moving], naive_gyro_yaw(t, gyro[:, 2], YAW0)[moving], truth[moving])
    print(f'{"naive gyro integration":28s} {naive.describe()}')


if __name__ == '__main__':
    main()
