"""Speed of joint identification: diagnose of three 10 s runs, and plan.

    python bench/bench_identification.py

Prints the wall time of (1) a joint diagnosis over the whole catalogue of
three 10 s runs of one hidden effect at 3, 5 and 6 Hz (target: at most 60 s
on a 2-core machine), and (2) plan over the feasible runs of a single run
whose effect the catalogue cannot identify alone (target: at least 30
candidate runs in at most 60 s). The runs are measured-style: the model
with a 0.71 ms integrator step (the analysis uses 1.25 ms), 0.5 mm tracking
noise.
"""

import math
import time

from mmir_sim.analysis.campaign import Campaign, model_name
from mmir_sim.analysis.diagnose import diagnose
from mmir_sim.analysis.plan import plan
from mmir_sim.analysis.runs import run_from_trajectory
from mmir_sim.analysis.synthetic import synthetic_run
from mmir_sim.model import create_effect

DATA_STEPS = 7


def _run(crank_hz, theta_deg, effect, seed):
    return run_from_trajectory(
        synthetic_run(
            'mmir_v2',
            'floor_tiles',
            crank_hz,
            math.radians(theta_deg),
            10.0,
            [effect],
            seed=seed,
            steps_per_sample=DATA_STEPS,
        )
    )


def main():
    """Time the joint diagnosis and the plan."""
    effect = create_effect('viscous_friction', mu_per_speed_s_per_m=1.0)
    runs = [_run(3.0, 0.0, effect, 1), _run(5.0, 0.0, effect, 2), _run(6.0, -20.0, effect, 3)]
    diagnose(Campaign(runs[:1]), ['mass_split'])  # load the compiled kernel first
    start = time.perf_counter()
    joint = diagnose(Campaign(runs))
    seconds = time.perf_counter() - start
    print(
        f'joint diagnosis, 3 runs of 10 s, {len(joint.ranking)} candidates fitted '
        f'({len(joint.ruled_out)} ruled out), {len(joint.pairs)} pairs: {seconds:.1f} s '
        f'wall (target 60 s), {joint.model_runs} model runs; identified: {joint.identified}, '
        f'selected: {model_name(joint.selected)}'
    )
    start = time.perf_counter()
    every = diagnose(Campaign(runs), direct_checks=False)
    seconds = time.perf_counter() - start
    print(
        f'the same with every candidate fitted (no direct checks), {len(every.ranking)} '
        f'candidates, {len(every.pairs)} pairs: {seconds:.1f} s wall (target 60 s); '
        f'selected: {model_name(every.selected)}'
    )

    single = diagnose(Campaign(runs[:1]))
    rivals = single.rivals if len(single.rivals) > 1 else single.ranking[:2]
    start = time.perf_counter()
    experiments = plan(
        Campaign(runs[:1]), [c.effects for c in rivals], [model_name(c.effects) for c in rivals]
    )
    seconds = time.perf_counter() - start
    best = experiments[0]
    print(
        f'plan, {len(rivals)} rivals ({", ".join(model_name(c.effects) for c in rivals)}), '
        f'{len(experiments)} candidate runs: {seconds:.1f} s wall (target 60 s); best: '
        f'{best.describe(single.noise_floor_m)}'
    )


if __name__ == '__main__':
    main()
