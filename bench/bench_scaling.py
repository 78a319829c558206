"""Scaling of the batch layer: cost per model run and per task, 1 and 2 workers, a forecast.

    python bench/bench_scaling.py [--repeats 3] [--skip-diagnose]

Prints, with the machine's load average beside each figure (the machine is
shared, so every timing is repeated and the best and the median are given):

1. the cost of one model run as a sweep makes it (10 s of mmir_v2 at 6 Hz on
   carpet, measured), in this process;
2. the cost of a task beyond its work: no-op tasks through a local cluster
   of 2 worker processes, and through the scheduler alone (one in-process
   worker with 64 threads, standing in for many workers);
3. a 64-run sweep (8 crank frequencies x 8 coupler lengths) run as
   `mmir-model sweep` runs it, with runs of 10 s and of 60 s (--sweep-seconds):
   serially, on a local cluster of 1 worker and of 2 (clusters started before
   the timing; their start-up is given apart), and the speed-up of 2 workers
   over 1 (target: at least 1.7) beside the cores the workers actually got;
4. `mmir-model diagnose` of a 12 s run, the whole command, with --workers 1
   and 2 (targets: at most 20 s and 10 s), and each candidate's fit alone;
5. the forecast for 16, 64 and 256 workers from these figures (docs/scaling.md):
   a sweep of N runs, and that diagnosis (its candidates' fits spread over
   the workers costliest first, the rest of the command as measured).
"""

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mmir_sim.batch import chunk_size, local_cluster, open_batch
from mmir_sim.batch.worker import warm_kernel
from mmir_sim.sweep.grid import combinations, parse_axis
from mmir_sim.sweep.measure import SweepSetup, measure_point

FORECAST_WORKERS = (16, 64, 256)


def load() -> str:
    """The 1-minute load average, as text."""
    return f'load {os.getloadavg()[0]:.1f}'


def timed(function, repeats: int) -> list[float]:
    """Wall times (s) of repeated calls."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return times


def spread(times: list[float], unit: float = 1.0, digits: int = 2) -> str:
    """'best b, median m (n runs)' in the unit given."""
    best, median = min(times) / unit, statistics.median(times) / unit
    return f'best {best:.{digits}f}, median {median:.{digits}f} ({len(times)} runs)'


def sweep_points(duration: float) -> tuple[list[dict], SweepSetup]:
    """The 64 points and the setup of the benchmark sweep, each run `duration` s long."""
    axes = [parse_axis('crank_hz=2.5:6:0.5'), parse_axis('coupler_length_m=0.035:0.07:0.005')]
    points = [{'theta_deg': 0.0, **p} for p in combinations(axes, ['carpet'])]
    return points, SweepSetup.create('mmir_v2', ['carpet'], [], duration)


def no_op(item):
    """A task that does nothing."""
    return item


def burn(seconds):
    """A task that uses `seconds` of CPU time."""
    start = time.process_time()
    while time.process_time() - start < seconds:
        pass
    return seconds


def free_cores(batch) -> float:
    """How many cores the batch's workers got: CPU seconds of burn tasks done per wall second.

    On a machine that others share, this is what bounds any speed-up.
    """
    tasks = [0.2] * (4 * batch.workers)
    batch.map(burn, tasks[: batch.workers], chunk=1)
    start = time.perf_counter()
    batch.map(burn, tasks, chunk=1)
    return sum(tasks) / (time.perf_counter() - start)


def task_overhead(repeats: int) -> tuple[float, float]:
    """Seconds per no-op task: through 2 worker processes; through the scheduler alone."""
    from distributed import Client, LocalCluster

    with open_batch(workers=2) as batch:
        batch.map(no_op, range(100), chunk=1)
        cluster_times = timed(lambda: batch.map(no_op, range(1000), chunk=1), repeats)
    with (
        LocalCluster(
            n_workers=1, threads_per_worker=64, processes=False, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        client.gather(client.map(no_op, range(100), pure=False))
        scheduler_times = timed(
            lambda: client.gather(client.map(no_op, range(5000), pure=False)), repeats
        )
    return min(cluster_times) / 1000, min(scheduler_times) / 5000


def diagnose_wall(run: Path, workers: int, repeats: int) -> list[float]:
    """Wall times (s) of the whole mmir-model diagnose command."""
    command = [
        sys.executable,
        '-m',
        'mmir_sim.cli',
        'diagnose',
        str(run),
        '--workers',
        str(workers),
        '--quiet',
    ]
    return timed(lambda: subprocess.run(command, check=True, capture_output=True), repeats)


def candidate_fits(path: Path) -> list[tuple[str, float]]:
    """Seconds of each candidate's fit (with its intervals) on the run, in this process."""
    from mmir_sim.analysis.campaign import load_campaign
    from mmir_sim.analysis.direct_checks import check_runs
    from mmir_sim.analysis.fit_tasks import FitJob, run_fit_job
    from mmir_sim.analysis.fitting import split_campaign
    from mmir_sim.model import effect_names

    campaign = load_campaign([str(path)])
    data = (campaign, split_campaign(campaign))
    ruled_out = check_runs(campaign.runs).ruled_out
    out = []
    for name in [n for n in effect_names() if n not in ruled_out]:
        start = time.perf_counter()
        run_fit_job(FitJob([], name), data)
        out.append((name, time.perf_counter() - start))
    return out


def makespan(seconds: list[float], workers: int) -> float:
    """Wall time of independent tasks handed out costliest first to `workers` workers."""
    finish = [0.0] * workers
    for t in sorted(seconds, reverse=True):
        finish[finish.index(min(finish))] += t
    return max(finish)


def sweep_speedup(duration: float, repeats: int) -> None:
    """Print the 64-run sweep of `duration`-second runs: serial, 1 and 2 workers, the ratio."""
    points, setup = sweep_points(duration)
    run_s = min(timed(lambda: measure_point(points[-1], setup), 3))
    results = {}
    serial = timed(lambda: [measure_point(p, setup) for p in points], repeats)
    print(
        f'3. sweep of {len(points)} runs of {duration:g} s: serial in this process '
        f'{spread(serial)} s; {load()}'
    )
    cores = {}
    for workers in (1, 2):
        start = time.perf_counter()
        with local_cluster(workers) as b:
            started = time.perf_counter() - start
            shared = b.share(setup)
            b.map(measure_point, points[:4], shared)  # workers warm
            cores[workers] = free_cores(b)
            times = timed(
                lambda b=b, s=shared: b.map(measure_point, points, s, item_seconds=run_s),
                repeats,
            )
        results[workers] = times
        print(
            f'   local cluster of {workers} worker(s): {spread(times)} s (started in '
            f'{started:.2f} s); its workers got {cores[workers]:.2f} cores of CPU; {load()}'
        )
    ratio = min(results[1]) / min(results[2])
    median_ratio = statistics.median(results[1]) / statistics.median(results[2])
    print(
        f'   2 workers against 1: {ratio:.2f}x (best), {median_ratio:.2f}x (median), with '
        f'{cores[2] / cores[1]:.2f}x the CPU; target 1.7x: '
        f'{"met" if ratio >= 1.7 else "not met"}; '
        f'against serial {min(serial) / min(results[2]):.2f}x'
    )


def main():
    """Measure, then forecast."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--skip-diagnose', action='store_true')
    parser.add_argument(
        '--sweep-seconds',
        type=float,
        nargs='+',
        default=[10.0, 60.0],
        help='simulated length of each run of the 64-run sweep (s; several: one sweep each)',
    )
    args = parser.parse_args()
    warm_kernel()
    points, setup = sweep_points(10.0)
    print(f'machine: {os.cpu_count()} cores, {load()} at the start')

    run_times = timed(lambda: measure_point(points[-1], setup), 5 * args.repeats)
    run_s = min(run_times)
    print(
        f'1. one model run (10 s at 6 Hz, carpet, measured): {spread(run_times, 1e-3, 1)} '
        f'ms; {load()}'
    )

    per_task, per_scheduled = task_overhead(args.repeats)
    print(
        f'2. per task beyond its work: {per_task * 1000:.2f} ms through 2 worker processes, '
        f'{per_scheduled * 1000:.3f} ms through the scheduler alone (64 threads); {load()}'
    )

    for duration in args.sweep_seconds:
        sweep_speedup(duration, args.repeats)

    fits = []
    diagnose_1 = None
    if not args.skip_diagnose:
        with tempfile.TemporaryDirectory() as folder:
            run = Path(folder) / 'run12.csv'
            subprocess.run(
                [
                    sys.executable,
                    '-m',
                    'mmir_sim.analysis.synthetic',
                    '--robot',
                    'mmir_v2',
                    '--surface',
                    'carpet',
                    '--crank-hz',
                    '6',
                    '--theta-deg',
                    '10',
                    '--duration',
                    '12',
                    '--effect',
                    'mass_split',
                    '--param',
                    'front_fraction=0.45',
                    '--seed',
                    '7',
                    '--out',
                    str(run),
                ],
                check=True,
                capture_output=True,
            )
            for workers, target in ((1, 20.0), (2, 10.0)):
                times = diagnose_wall(run, workers, args.repeats)
                diagnose_1 = diagnose_1 or min(times)
                print(
                    f'4. diagnose of a 12 s run, --workers {workers}: {spread(times, 1, 1)} s '
                    f'wall; target {target:g} s: '
                    f'{"met" if min(times) <= target else "not met"}; {load()}'
                )
            fits = candidate_fits(run)
            print(
                '   each candidate fitted alone: '
                + ', '.join(f'{name} {seconds:.2f} s' for name, seconds in fits)
                + f'; {load()}'
            )

    print(
        '5. forecast (docs/scaling.md): a sweep of N runs in T = N / k tasks of k runs on W '
        "workers takes ceil(T / W) k c + T o, c the run, o the scheduler's per-task cost, k "
        'from mmir_sim.batch.chunk_size'
    )
    for n in (64, 1024, 16384):
        cells = []
        for w in FORECAST_WORKERS:
            k = chunk_size(n, w, run_s)
            tasks = math.ceil(n / k)
            wall = math.ceil(tasks / w) * k * run_s + tasks * per_scheduled
            cells.append(f'{w} workers {wall:.3f} s ({n * 10.0 / wall:,.0f} simulated s/s)')
        print(f'   {n:6d} runs: ' + '; '.join(cells))
    if fits:
        rest = diagnose_1 - sum(t for _, t in fits)
        cells = [
            f'{w} workers {rest + makespan([t for _, t in fits], w):.1f} s'
            for w in (1, 2, *FORECAST_WORKERS)
        ]
        print(
            f"   diagnose of the 12 s run ({rest:.1f} s outside the candidates' fits): "
            + '; '.join(cells)
        )


if __name__ == '__main__':
    main()
