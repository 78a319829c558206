"""What a worker does around each chunk of tasks: effect files, compiled kernel, the calls."""

from __future__ import annotations

_LOADED: set[str] = set()  # effect files this process has loaded
_WARM = False


def warm_kernel() -> None:
    """Load (or compile and cache) the kernel for every problem size, once per process.

    Problem sizes: plain, with the crank motor, with slider play, with both
    (model/kernel.py); a tiny run of each.
    """
    global _WARM
    if _WARM:
        return
    from ..model import CommandSchedule, ModelParameters, create_effect, simulate

    params = ModelParameters.load('mmir_v2', 'carpet')
    motor = create_effect('motor_torque_speed')
    play = create_effect('crank_backlash', gap_m=0.0005)
    for effects in ([], [motor], [play], [motor, play]):
        simulate(params, CommandSchedule.constant(6.0), 0.01, effects=effects)
    _WARM = True


def load_effect_files(paths) -> None:
    """Register the effects of these files in this process (each file once)."""
    from ..model.effects import load_effect_file

    for path in paths:
        if path not in _LOADED:
            load_effect_file(path)
            _LOADED.add(path)


def run_chunk(function, effect_files, items, *shared) -> list:
    """[function(item, *shared) for item in items], with the effect files loaded first."""
    load_effect_files(effect_files)
    return [function(item, *shared) for item in items]
