"""Speed of the dynamic model: simulated seconds per wall second on one core.

    python bench/bench_model.py

Prints the figure for a single 10 s MMIR V2 run at 6 Hz on carpet and for a
batch of 64 parameter variants (mass split and friction scale), each at the
default step (1.25 ms, which the analysis tools use too) and at 5 ms (one
step per 200 Hz sample). Targets (issue 3): 1000x real time single, 20,000
simulated s per wall s for the batch.
"""

import time

import numpy as np

from mmir_sim.model import CommandSchedule, ModelParameters, create_effect, simulate

DURATION_S = 10.0


def best_time(function, repeats=10):
    """Smallest wall time of several calls (s)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    """Time the single run and the batch at both steps."""
    params = ModelParameters.load('mmir_v2', 'carpet')
    schedule = CommandSchedule.constant(6.0)
    simulate(params, schedule, 1.0)   # compile / load the cached kernel
    variants = []
    for front in np.linspace(0.42, 0.58, 8):
        for scale in np.linspace(0.9, 1.1, 8):
            variant = params.copy()
            variant.friction[:, :4] *= scale
            variants.append((variant, [create_effect('mass_split', front_fraction=front)]))
    print(f'model speed, one core, {DURATION_S:.0f} s runs of mmir_v2 on carpet at 6 Hz')
    for steps, label in ((4, 'default step 1.25 ms'), (1, 'step 5 ms')):
        single = best_time(lambda n=steps: simulate(params, schedule, DURATION_S,
                                                    steps_per_sample=n))
        batch = best_time(lambda n=steps: [simulate(v, schedule, DURATION_S, effects=e,
                                                    steps_per_sample=n) for v, e in variants],
                          repeats=2)
        print(f'  {label}: single run {DURATION_S / single:8.0f} x real time '
              f'({single * 1000:.1f} ms); batch of {len(variants)} '
              f'{len(variants) * DURATION_S / batch:8.0f} simulated s per wall s '
              f'({batch:.2f} s)')


if __name__ == '__main__':
    main()
