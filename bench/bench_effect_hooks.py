"""Cost of effects that act at every step (forces, normal loads, friction) against the base run.

    python bench/bench_effect_hooks.py

Times a 10 s V2 run at 6 Hz on carpet with a slight turn, the base model
and the base model with one per-step effect of each kind (a slope, a load
that moves with the gait, a patch of floor), and prints each run's wall
time and its ratio to the base run (target: at most 2). Compilation is done
before the timing; each figure is the best of several repeats.
"""

import math
import time
from pathlib import Path

from mmir_sim.model import CommandSchedule, ModelParameters, create_effect, simulate
from mmir_sim.model.effects import load_effect_file

KINDS = (
    Path(__file__).resolve().parents[1]
    / 'ros2_ws'
    / 'src'
    / 'mmir_sim'
    / 'test'
    / 'data'
    / 'per_step_effects.py'
)
REPEATS = 7


def _best_time(params, commands, effects) -> float:
    simulate(params, commands, 1.0, effects=effects)
    best = math.inf
    for _ in range(REPEATS):
        start = time.perf_counter()
        simulate(params, commands, 10.0, effects=effects)
        best = min(best, time.perf_counter() - start)
    return best


def main():
    """Print the cost of each kind of per-step effect."""
    load_effect_file(KINDS)
    params = ModelParameters.load('mmir_v2', 'carpet')
    commands = CommandSchedule.constant(6.0, math.radians(10.0))
    base = _best_time(params, commands, [])
    print(f'base run, 10 s simulated: {base * 1000:.1f} ms wall')
    for label, effect in (
        ('slope (forces)', create_effect('slope', angle_deg=2.0, downhill_deg=30.0)),
        ('pitch (normal_load)', create_effect('pitch', transfer=0.15)),
        ('dusty_patch (friction)', create_effect('dusty_patch', start_m=0.5, hook=0.7)),
    ):
        seconds = _best_time(params, commands, [effect])
        print(
            f'{label:24s} {seconds * 1000:6.1f} ms wall, {seconds / base:.2f} x the base run '
            '(target 2)'
        )


if __name__ == '__main__':
    main()
