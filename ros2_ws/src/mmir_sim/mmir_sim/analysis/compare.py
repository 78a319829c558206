"""Compare the model with a run: one continuous replay with the run's own inputs.

The model starts from the run's first gait cycle (its measured pose, at
rest, the crank at full extension) and follows the run's commands to the
end; the errors are reported over time and summarised.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..model.metrics import average_path_velocity
from .replay import STEPS_PER_SAMPLE, Replay, Replayer, whole_run_segment
from .runs import Run


@dataclass
class Comparison:
    """Model against measurement over a whole run.

    errors_m: (n, 2) planar position error of each module over time (m);
    heading_error_rad: (n, 2) measured minus model heading of each module;
    cycle_times_s and cycle_displacement_m: per gait cycle, the measured and
    model forward displacement of the robot's midpoint, (cycles, 2).
    """

    run: Run
    replay: Replay
    errors_m: np.ndarray
    heading_error_rad: np.ndarray
    cycle_times_s: np.ndarray
    cycle_displacement_m: np.ndarray
    measured_speed_m_s: float
    model_speed_m_s: float

    @property
    def rmse_position_m(self) -> float:
        """RMSE of both modules' planar positions (m)."""
        return float(np.sqrt(np.nanmean(self.errors_m**2)))

    def module_rmse_m(self, module: int) -> float:
        """RMSE of one module's planar position (m): 0 electronics, 1 motor."""
        return float(np.sqrt(np.nanmean(self.errors_m[:, module] ** 2)))

    @property
    def heading_rmse_rad(self) -> float:
        """RMS heading error over both modules (rad)."""
        return float(np.sqrt(np.nanmean(self.heading_error_rad**2)))

    @property
    def speed_error_percent(self) -> float:
        """Model average forward velocity against the measured one (%)."""
        if self.measured_speed_m_s == 0.0:
            return math.nan
        return (
            100.0 * (self.model_speed_m_s - self.measured_speed_m_s) / abs(self.measured_speed_m_s)
        )

    def summary_lines(self) -> list[str]:
        """What a person wants to read first."""
        per_cycle = np.nanmean(self.cycle_displacement_m, axis=0) * 1000.0
        return [
            f'{self.run.source}: {self.run.params.robot} on {self.run.params.surface}, '
            f'{self.run.t[-1] - self.run.t[0]:.1f} s, {self.run.cycle_starts.size - 1} gait '
            f'cycles, tracking noise {self.run.noise_m * 1000:.2f} mm',
            f'  position RMSE {self.rmse_position_m * 1000:.2f} mm (electronics '
            f'{self.module_rmse_m(0) * 1000:.2f}, motor {self.module_rmse_m(1) * 1000:.2f}), '
            f'final error {np.nanmax(self.errors_m[-1]) * 1000:.1f} mm',
            f'  heading RMSE {math.degrees(self.heading_rmse_rad):.2f} deg',
            f'  average forward velocity: measured {self.measured_speed_m_s * 1000:.1f} mm/s, '
            f'model {self.model_speed_m_s * 1000:.1f} mm/s ({self.speed_error_percent:+.1f} %)',
            f'  displacement per cycle: measured {per_cycle[0]:.2f} mm, model '
            f'{per_cycle[1]:.2f} mm',
        ]


def compare(run: Run, params, effects=(), steps_per_sample: int = STEPS_PER_SAMPLE) -> Comparison:
    """Replay the whole run through the model and measure the error."""
    replay = Replayer(run, whole_run_segment(run), steps_per_sample).replay(params, effects)
    errors = replay.position_errors(run)
    traj = run.trajectory
    model_heading = np.unwrap(np.nan_to_num(replay.poses[:, [2, 5]]), axis=0)
    heading = np.column_stack([np.unwrap(traj.phi1), np.unwrap(traj.phi2)]) - model_heading
    heading[~np.isfinite(replay.poses[:, [2, 5]])] = np.nan
    covered = np.isfinite(replay.poses[:, 0])
    t = traj.t[covered]
    model = replay.poses[covered]
    measured = traj.poses()[covered]
    crank = traj.crank_hz[covered]
    starts = run.cycle_starts
    displacement = []
    for a, b in itertools.pairwise(starts):
        pair = []
        for poses in (measured, model):
            mid_x = 0.5 * (poses[:, 0] + poses[:, 3])
            mid_y = 0.5 * (poses[:, 1] + poses[:, 4])
            heading_a = np.interp(a, t, np.unwrap(poses[:, 5]))
            dx = np.interp(b, t, mid_x) - np.interp(a, t, mid_x)
            dy = np.interp(b, t, mid_y) - np.interp(a, t, mid_y)
            pair.append(math.cos(heading_a) * dx + math.sin(heading_a) * dy)
        displacement.append(pair)
    return Comparison(
        run=run,
        replay=replay,
        errors_m=errors,
        heading_error_rad=heading,
        cycle_times_s=np.asarray(starts[:-1]),
        cycle_displacement_m=np.array(displacement),
        measured_speed_m_s=average_path_velocity(t, measured, crank),
        model_speed_m_s=average_path_velocity(t, model, crank),
    )
