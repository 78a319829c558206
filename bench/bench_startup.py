"""Start-up of mmir-model where users wait: --help and a 1 s simulation, warm cache.

    python bench/bench_startup.py [--repeats 10]

Runs the command users type (`mmir-model` on PATH after `source env.sh`,
else this Python with -m mmir_sim.cli), once to warm the caches, then
`--repeats` times each, and prints the best and median wall times with the
machine's load average (the machine is shared). Targets: --help at most
0.5 s, `simulate --duration 1` at most 1.0 s. Also prints what the parser
imports (nothing of numpy, numba, scipy, matplotlib or dask: it must not).
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def command() -> list[str]:
    """How users start mmir-model here."""
    found = shutil.which('mmir-model')
    return [found] if found else [sys.executable, '-m', 'mmir_sim.cli']


def wall_times(args: list[str], repeats: int) -> list[float]:
    """Wall times (s) of repeated runs of a command (after one warm-up run)."""
    subprocess.run(args, check=True, capture_output=True)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(args, check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return times


def main():
    """Time both commands."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--repeats', type=int, default=10)
    args = parser.parse_args()
    mmir_model = command()
    print(
        f'{" ".join(mmir_model)}; {os.cpu_count()} cores, load '
        f'{os.getloadavg()[0]:.1f} at the start'
    )
    with tempfile.TemporaryDirectory() as folder:
        cases = (
            ('--help', ['--help'], 0.5),
            (
                'simulate --duration 1',
                ['simulate', '--duration', '1', '--out', os.path.join(folder, 'run.csv')],
                1.0,
            ),
        )
        for label, extra, target in cases:
            times = wall_times(mmir_model + extra, args.repeats)
            best, median = min(times), statistics.median(times)
            verdict = (
                'met' if median <= target else ('met at best' if best <= target else 'not met')
            )
            print(
                f'mmir-model {label}: best {best:.2f} s, median {median:.2f} s, worst '
                f'{max(times):.2f} s ({len(times)} runs, load {os.getloadavg()[0]:.1f}); '
                f'target {target:g} s: {verdict}'
            )
    probe = (
        'import sys\nfrom mmir_sim.cli import build_parser\nbuild_parser()\n'
        "print(' '.join(m for m in ('numpy', 'numba', 'scipy', 'matplotlib', 'dask') "
        'if m in sys.modules) or "none of numpy, numba, scipy, matplotlib, dask")'
    )
    done = subprocess.run(
        [sys.executable, '-c', probe], check=True, capture_output=True, text=True
    )
    print(f'the parser imports: {done.stdout.strip()}')


if __name__ == '__main__':
    main()
