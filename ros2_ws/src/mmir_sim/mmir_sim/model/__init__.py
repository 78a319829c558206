"""The MMIR dynamic model: two planar modules, a slider-crank, anisotropic friction.

Plain numpy/numba, no ROS. Typical use::

    from mmir_sim.model import ModelParameters, CommandSchedule, simulate
    params = ModelParameters.load('mmir_v2', 'carpet')
    run = simulate(params, CommandSchedule.constant(6.0), duration_s=10.0)
"""

from .commands import CommandError, CommandSchedule
from .effects import Effect, EffectError, EffectParameter, create_effect, effect_names
from .gait_map import command_curves, speed_curve, turn_curves
from .imu import imu_signals
from .metrics import average_forward_velocity, back_slip_percent, peak_module_speed
from .parameters import STANDARD_GRAVITY, ModelParameters
from .simulate import Simulation, StepWork, apply_effects, simulate
from .stepper import ModelSample, ModelStepper
from .trajectory import (
    ImuSeries,
    Trajectory,
    TrajectoryError,
    read_trajectory_csv,
    write_trajectory_csv,
)

__all__ = [
    'STANDARD_GRAVITY',
    'CommandError',
    'CommandSchedule',
    'Effect',
    'EffectError',
    'EffectParameter',
    'ImuSeries',
    'ModelParameters',
    'ModelSample',
    'ModelStepper',
    'Simulation',
    'StepWork',
    'Trajectory',
    'TrajectoryError',
    'apply_effects',
    'average_forward_velocity',
    'back_slip_percent',
    'command_curves',
    'create_effect',
    'effect_names',
    'imu_signals',
    'peak_module_speed',
    'read_trajectory_csv',
    'simulate',
    'speed_curve',
    'turn_curves',
    'write_trajectory_csv',
]
